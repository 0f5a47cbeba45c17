"""The plugin packages and the index of their plugins: which module registers each name
(its @register decorator). A scene load imports only the modules of the plugins it names;
listing every plugin imports them all.

A new plugin is a new module in one of these packages plus its line in INDEX
(``python tools/plugin_index.py`` rewrites INDEX; tests/test_startup.py checks it).
"""
import importlib
import pkgutil

PACKAGES = ("scene", "shapes", "bsdfs", "emitters", "textures", "sensors", "film", "samplers", "integrators",
            "volumes", "phase", "media")

#: The classes the format layer wraps a plain value in (Properties.get_texture, get_volume),
#: as Mitsuba's Properties asks its PluginManager: category -> (module below pbr, class);
#: "mode": the colour mode of a load by name (pbr.spectral.mode.named), "modal_texture": a
#: constant colour in a mode other than RGB (pbr.textures.modal.constant).
WRAPPERS = {"texture": ("textures.constant", "ConstantTexture"), "volume": ("volumes.const", "ConstVolume"),
            "mode": ("spectral.mode", "named"), "modal_texture": ("textures.modal", "constant")}

#: Plugin name -> the module (below pbr) that registers it.
INDEX = {
    "blendbsdf": "bsdfs.blendbsdf",
    "bumpmap": "bsdfs.bumpmap",
    "circular": "bsdfs.circular",
    "coatedconductor": "bsdfs.coatedconductor",
    "coateddiffuse": "bsdfs.coateddiffuse",
    "conductor": "bsdfs.conductor",
    "dielectric": "bsdfs.dielectric",
    "diffuse": "bsdfs.diffuse",
    "hair": "bsdfs.hair",
    "mask": "bsdfs.mask",
    "measured": "bsdfs.measured",
    "measured_polarized": "bsdfs.measured_polarized",
    "normalmap": "bsdfs.normalmap",
    "null": "bsdfs.null",
    "phong": "bsdfs.phong",
    "plastic": "bsdfs.plastic",
    "polarizer": "bsdfs.polarizer",
    "pplastic": "bsdfs.pplastic",
    "principled": "bsdfs.principled",
    "principledthin": "bsdfs.principledthin",
    "retarder": "bsdfs.retarder",
    "roughconductor": "bsdfs.roughconductor",
    "roughdielectric": "bsdfs.roughdielectric",
    "roughplastic": "bsdfs.roughplastic",
    "thindielectric": "bsdfs.thindielectric",
    "twosided": "bsdfs.twosided",
    "area": "emitters.area",
    "constant": "emitters.constant",
    "directional": "emitters.directional",
    "directionalarea": "emitters.directionalarea",
    "envmap": "emitters.envmap",
    "point": "emitters.point",
    "projector": "emitters.projector",
    "spot": "emitters.spot",
    "sunsky": "emitters.sunsky",
    "timed_sunsky": "emitters.timed_sunsky",
    "hdrfilm": "film.hdrfilm",
    "box": "film.rfilter", "catmullrom": "film.rfilter", "gaussian": "film.rfilter", "lanczos": "film.rfilter", "mitchell": "film.rfilter", "tent": "film.rfilter",
    "specfilm": "film.specfilm",
    "aov": "integrators.aov",
    "depth": "integrators.depth",
    "direct": "integrators.direct",
    "moment": "integrators.moment",
    "path": "integrators.path",
    "prb": "integrators.prb",
    "prb_basic": "integrators.prb_basic",
    "ptracer": "integrators.ptracer",
    "simplevolpath": "integrators.simplevolpath",
    "volpath": "integrators.volpath",
    "volpathmis": "integrators.volpathmis",
    "whitted": "integrators.whitted",
    "heterogeneous": "media.heterogeneous",
    "homogeneous": "media.homogeneous",
    "blendphase": "phase.blendphase",
    "hg": "phase.hg",
    "isotropic": "phase.isotropic",
    "rayleigh": "phase.rayleigh",
    "sggx": "phase.sggx",
    "tabphase": "phase.tabphase",
    "halton": "samplers.halton",
    "independent": "samplers.independent",
    "ldsampler": "samplers.ldsampler",
    "multijitter": "samplers.multijitter",
    "orthogonal": "samplers.orthogonal",
    "pmj02bn": "samplers.pmj02bn",
    "sobol": "samplers.sobol",
    "stratified": "samplers.stratified",
    "zsobol": "samplers.zsobol",
    "scene": "scene.scene",
    "batch": "sensors.batch",
    "distant": "sensors.distant",
    "irradiancemeter": "sensors.irradiancemeter",
    "orthographic": "sensors.orthographic",
    "perspective": "sensors.perspective",
    "radiancemeter": "sensors.radiancemeter",
    "thinlens": "sensors.thinlens",
    "bezierpatch": "shapes.bezierpatch",
    "blender": "shapes.blender",
    "bsplinecurve": "shapes.bsplinecurve",
    "cube": "shapes.cube",
    "cylinder": "shapes.cylinder",
    "disk": "shapes.disk",
    "ellipsoids": "shapes.ellipsoids",
    "ellipsoidsmesh": "shapes.ellipsoidsmesh",
    "instance": "shapes.instance",
    "linearcurve": "shapes.linearcurve",
    "loopsubdiv": "shapes.loopsubdiv",
    "merge": "shapes.merge",
    "obj": "shapes.obj",
    "ply": "shapes.ply",
    "rectangle": "shapes.rectangle",
    "sdfgrid": "shapes.sdfgrid",
    "serialized": "shapes.serialized",
    "shapegroup": "shapes.shapegroup",
    "sphere": "shapes.sphere",
    "bitmap": "textures.bitmap",
    "blackbody": "textures.blackbody",
    "checkerboard": "textures.checkerboard",
    "d65": "textures.d65",
    "irregular": "textures.irregular",
    "mesh_attribute": "textures.mesh_attribute",
    "rawconstant": "textures.rawconstant",
    "regular": "textures.regular",
    "srgb": "textures.srgb",
    "uniform": "textures.uniform",
    "volume": "textures.volume",
    "constvolume": "volumes.const",
    "gridvolume": "volumes.grid",
}


def import_all():
    for pkg_name in PACKAGES:
        pkg = importlib.import_module(f"{__package__}.{pkg_name}")
        for info in pkgutil.iter_modules(pkg.__path__):
            importlib.import_module(f"{pkg.__name__}.{info.name}")
