"""The scene that assembles the plugins (Mitsuba's src/render, above its src/core: here
pbr.core): shapes in one accelerator, emitters, BSDFs, media, sensors and the integrator.
It sits above every plugin package; none of them imports it."""
