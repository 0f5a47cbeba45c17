"""Render tests/data/specfilm_cbox's reference with Mitsuba's llvm_ad_spectral: the mean of
each specfilm band (reference.exr) and the variance of that mean per pixel and band
(reference_var.exr), estimated from PASSES independent passes (seeds 0 … PASSES − 1):

    python tools/make_specfilm_reference.py [total spp, default 16384]

tests/test_spectral_media.py judges pbr's specfilm against it.
"""
import json
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
FOLDER = ROOT / "tests" / "data" / "specfilm_cbox"
PASSES = 16


def main(spp: int = 16384) -> None:
    sys.path.insert(0, str(ROOT))
    import pbr  # noqa: F401  (first: it picks Dr.Jit's LLVM library)
    from pbr.image import Image, write_exr
    import mitsuba as mi
    mi.set_variant("llvm_ad_spectral")
    scene = mi.load_file(str(FOLDER / "scene.xml"))
    names = [n for n in ("blue", "yellow", "wide")]
    start = time.time()
    passes = np.stack([np.array(mi.render(scene, spp=spp // PASSES, seed=seed), np.float64)
                       for seed in range(PASSES)])
    mean = passes.mean(axis=0)
    var_of_mean = passes.var(axis=0, ddof=1) / PASSES
    write_exr(FOLDER / "reference.exr", Image(mean.astype(np.float32), tuple(names)))
    write_exr(FOLDER / "reference_var.exr", Image(var_of_mean.astype(np.float32), tuple(names)))
    meta = {"mitsuba_version": mi.__version__, "variant": "llvm_ad_spectral", "spp": spp, "passes": PASSES,
            "channels": names, "seconds": round(time.time() - start, 2),
            "mean": "reference.exr: each band's mean, ∫ w(λ) L(λ) dλ",
            "variance": "reference_var.exr: variance of that mean, from the passes"}
    (FOLDER / "reference.json").write_text(json.dumps(meta, indent=2) + "\n")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:]))
