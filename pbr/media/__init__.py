"""Participating media: homogeneous and heterogeneous, with their MediumInteraction."""
