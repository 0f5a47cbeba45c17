"""Frozen render passes (pbr.renderer.FrozenPass): the image of an unfrozen render bit for
bit, whatever the passes; a second render traces nothing; an edit is never replayed stale."""
import numpy as np
import pytest

import pbr
from pbr import renderer
from pbr.core.transform import Transform
from pbr.freeze import state
from pbr.integrators.path import PathIntegrator


def small_scene(radiance=4.0, accel="bvh"):
    """A sphere on a plane under an area light, path traced (BSDF and emitter sampling, MIS)."""
    return pbr.load_dict({
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 4},
        "floor": {"type": "rectangle", "bsdf": {"type": "diffuse"}, "to_world": Transform.scale([3, 3, 1])},
        "ball": {"type": "sphere", "center": [0, 0, 0.5], "radius": 0.5,
                 "bsdf": {"type": "roughconductor", "alpha": 0.2}},
        "light": {"type": "rectangle",
                  "to_world": Transform.translate([0, 0, 3]) @ Transform.rotate([1, 0, 0], 180) @ Transform.scale(0.5),
                  "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [radiance] * 3}}},
        "sensor": {"type": "perspective", "fov": 45,
                   "to_world": Transform.lookat([0, -4, 2.5], [0, 0, 0.4], [0, 0, 1]),
                   "film": {"type": "hdrfilm", "width": 12, "height": 10, "rfilter": {"type": "gaussian"}}},
    }, accel=accel)


def accels():
    """The BVH, and Embree where it loads."""
    from pbr.accel import embree
    return ["bvh"] + (["embree"] if embree.available()[0] else [])


@pytest.fixture
def traces(monkeypatch):
    """Counts the integrator's traced samples (calls of PathIntegrator.sample_channels)."""
    count = [0]
    original = PathIntegrator.sample_channels

    def counted(self, *args, **kwargs):
        count[0] += 1
        return original(self, *args, **kwargs)

    monkeypatch.setattr(PathIntegrator, "sample_channels", counted)
    return count


@pytest.mark.parametrize("accel", accels())
@pytest.mark.parametrize("max_lanes", [renderer.DEFAULT_MAX_LANES, 100, 37])
def test_frozen_renders_are_those_of_unfrozen_ones(monkeypatch, max_lanes, accel):
    """Passes of 100 lanes: pixel blocks × 1-spp chunks; 37: a sweep's remainder pass too."""
    scene = small_scene(accel=accel)
    frozen = [pbr.render(scene, spp=6, seed=2, max_lanes=max_lanes).numpy() for _ in range(2)]
    monkeypatch.setenv("PBR_FREEZE", "0")
    unfrozen = pbr.render(scene, spp=6, seed=2, max_lanes=max_lanes).numpy()
    assert np.any(unfrozen != 0)
    for img in frozen:
        np.testing.assert_array_equal(img, unfrozen)


@pytest.mark.parametrize("accel", accels())
def test_a_second_render_traces_nothing(traces, accel):
    scene = small_scene(accel=accel)
    first = pbr.render(scene, spp=6, seed=2, max_lanes=100)
    traced = traces[0]
    assert traced >= 1
    second = pbr.render(scene, spp=6, seed=2, max_lanes=100)
    assert second.stats.passes == first.stats.passes > 1
    assert traces[0] == traced
    np.testing.assert_array_equal(first.numpy(), second.numpy())


def _launched(scene, **kwargs) -> list:
    """The hashes of the JIT kernels a render launches, in launch order."""
    import drjit as dr
    with dr.scoped_set_flag(dr.JitFlag.KernelHistory, True):
        dr.kernel_history_clear()
        pbr.render(scene, **kwargs).numpy()
        dr.sync_thread()
        return [k["hash"] for k in dr.kernel_history() if k["type"] == dr.KernelType.JIT]


@pytest.mark.parametrize("accel", accels())
def test_a_replayed_render_launches_the_traced_kernels(traces, accel):
    """The second render launches the kernels the first traced, the same ones in the same
    order (Dr.Jit's kernel history), with no tracing."""
    scene = small_scene(accel=accel)
    first = _launched(scene, spp=4, seed=5, max_lanes=100)
    traced = traces[0]
    second = _launched(scene, spp=4, seed=5, max_lanes=100)
    assert traces[0] == traced and len(first) > 1
    assert second == first


@pytest.mark.parametrize("accel", accels())
def test_freezing_can_be_turned_off(traces, monkeypatch, accel):
    monkeypatch.setenv("PBR_FREEZE", "0")
    scene = small_scene(accel=accel)
    passes = sum(pbr.render(scene, spp=2, max_lanes=100).stats.passes for _ in range(2))
    assert traces[0] == passes


def test_another_seed_replays_with_its_own_samples(traces):
    """The seed is an input of the pass (a jt.UInt32): another seed replays the recording, with
    its own samples (the image an unfrozen render of that seed gives), not the first seed's."""
    scene = small_scene()
    a = pbr.render(scene, spp=4, seed=1).numpy()
    traced = traces[0]
    b = pbr.render(scene, spp=4, seed=2).numpy()
    assert traces[0] == traced                  # replayed, not traced again
    assert not np.array_equal(a, b)
    np.testing.assert_array_equal(pbr.render(scene, spp=4, seed=1).numpy(), a)
    with pytest.MonkeyPatch.context() as m:
        m.setenv("PBR_FREEZE", "0")
        np.testing.assert_array_equal(pbr.render(small_scene(), spp=4, seed=2).numpy(), b)


def test_an_edited_scene_is_not_replayed_stale(monkeypatch):
    """Replacing an emitter's radiance (a Dr.Jit array) or a Python value the kernel bakes in
    (the integrator's depth) gives the image of the edited scene, as an unfrozen render."""
    scene = small_scene()
    pbr.render(scene, spp=4)
    emitter = next(e for e in scene.emitters if e.is_area)
    brighter = small_scene(radiance=8.0)
    changed = [k for k, v in vars(emitter).items()
               if not (v is getattr(next(e for e in brighter.emitters if e.is_area), k, None))]
    for k in changed:
        setattr(emitter, k, getattr(next(e for e in brighter.emitters if e.is_area), k))
    scene.integrator.max_depth = 2
    frozen = pbr.render(scene, spp=4).numpy()
    monkeypatch.setenv("PBR_FREEZE", "0")
    np.testing.assert_array_equal(frozen, pbr.render(scene, spp=4).numpy())
    brighter.integrator.max_depth = 2
    np.testing.assert_array_equal(frozen, pbr.render(brighter, spp=4).numpy())


def test_another_integrator_is_not_replayed_stale():
    scene = small_scene()
    path = pbr.render(scene, spp=2).numpy()
    depth = pbr.render(scene, spp=2, integrator=pbr.load_dict({"type": "depth"})).numpy()
    assert not np.array_equal(path, depth)


def test_state_lists_closures_and_skips_bookkeeping():
    """Arrays held in closures (kind tables) are inputs; the scene's pass sizes are not."""
    import drjit as dr
    from pbr import jit as jt
    column = jt.Float(1, 2)

    class Holder:
        FREEZE_SKIP = ("cache",)

        def __init__(self):
            self.get = lambda i: dr.gather(jt.Float, column, i)
            self.cache = {"lanes": 3}

    h = Holder()
    listed = state([h])
    assert any(x is column for x in listed)
    h.cache["lanes"] = 4
    assert [repr(x) for x in state([h])] == [repr(x) for x in listed]


def test_empty_arrays_are_keys_not_inputs():
    """An empty array (a mesh with no faces) has no variable (index 0), which dr.freeze
    cannot take as an input: it is a key entry; a scene holding one renders frozen."""
    import drjit as dr
    from pbr import jit as jt
    listed = state([{"faces": jt.UInt32(), "positions": dr.zeros(jt.Array3f, 0)}])
    assert not any(dr.is_array_v(x) for x in listed)
    assert [x for x in listed if x[0] == "empty"] == [("empty", "UInt"), ("empty", "Array3f")]
    scene = pbr.load_dict({"type": "scene", "sky": {"type": "constant"},
                           "ball": {"type": "sphere"},
                           "sensor": {"type": "perspective", "film": {"type": "hdrfilm", "width": 8, "height": 8}}})
    scene.empty = jt.Float()
    a = np.asarray(pbr.render(scene, spp=2, progress=False))
    b = np.asarray(pbr.render(scene, spp=2, progress=False))
    assert np.array_equal(a, b) and scene.frozen_pass is not None


@pytest.mark.parametrize("limit", ["MAX_FROZEN_ENTRIES", "MAX_FROZEN_HOST_BYTES"])
def test_a_scene_of_a_large_state_is_traced(traces, monkeypatch, limit):
    """Walking a large state costs more than tracing: such a scene's passes are not frozen."""
    monkeypatch.setattr(renderer, limit, 0)
    scene = small_scene()
    passes = sum(pbr.render(scene, spp=2, max_lanes=100).stats.passes for _ in range(2))
    assert traces[0] == passes


def test_state_lists_embree_handles_and_entry_points():
    """A frozen pass's inputs hold what its Embree nodes point through: the scene handle and
    every adapter entry point, each an array whose data is the pointer (dr.freeze's rule)."""
    import ctypes

    from pbr.accel import embree, embree_abi
    if not embree.available()[0]:
        pytest.skip("Embree is not available")
    scene = small_scene(accel="embree")
    listed = {id(x) for x in state([scene])}
    native, libs = scene.accel._embree, embree._require()
    pointers = {(False, w): f for w, f in libs.adapter.intersect.items()}
    pointers |= {(True, w): f for w, f in libs.adapter.occluded.items()}
    arrays = [(native._handle, native._scene)] + [(libs.entries[k], f) for k, f in pointers.items()]
    assert len(arrays) == 1 + 2 * len(embree_abi.WIDTHS)
    for array, pointer in arrays:
        assert id(array) in listed
        data = ctypes.c_void_p()
        libs.jit.dec_ref(libs.jit.var_data(array.index, ctypes.byref(data)))   # a new reference
        assert data.value == pointer


def test_a_frozen_embree_scene_is_released():
    """An Embree scene's passes are recorded and replayed (its handle and the adapter's entry
    points are inputs); dropped, its recordings hold nothing: its Embree scene is released."""
    import gc

    import drjit as dr
    from pbr.accel import embree
    if not embree.available()[0]:
        pytest.skip("Embree is not available")
    gc.collect()
    dr.sync_thread()
    before = embree.live_scenes()
    scene = small_scene(accel="embree")
    assert embree.live_scenes() > before
    images = [pbr.render(scene, spp=2, seed=3, max_lanes=100).numpy() for _ in range(2)]
    assert scene.frozen_pass.traced is False
    np.testing.assert_array_equal(images[0], images[1])
    del scene
    gc.collect()
    dr.sync_thread()
    assert embree.live_scenes() == before


def test_a_pass_freezing_cannot_record_is_traced(monkeypatch):
    """An array no object holds (here a module-level one) is an input dr.freeze cannot see: it
    refuses to record, and the scene's passes are traced, to the unfrozen image."""
    import drjit as dr
    from pbr import jit as jt
    hidden = jt.Float(1.0, 2.0)
    dr.make_opaque(hidden)
    original = PathIntegrator.sample_channels

    def reads_hidden(self, *args, **kwargs):
        values = original(self, *args, **kwargs)
        return [v * dr.gather(jt.Float, hidden, jt.UInt32(0)) for v in values]   # × 1: exact

    monkeypatch.setattr(PathIntegrator, "sample_channels", reads_hidden)
    scene = small_scene()
    frozen = [pbr.render(scene, spp=3, seed=4).numpy() for _ in range(2)]
    assert scene.frozen_pass.traced
    monkeypatch.setenv("PBR_FREEZE", "0")
    unfrozen = pbr.render(scene, spp=3, seed=4).numpy()
    for img in frozen:
        np.testing.assert_array_equal(img, unfrozen)


def test_an_array_made_from_numpy_while_recording_traces_the_pass(monkeypatch):
    """Dr.Jit 1.5 aborts the process where an array that maps a numpy buffer is freed inside a
    recording; pbr.jit refuses to make one there, and the renderer traces the pass instead:
    the same image, no crash."""
    import drjit as dr
    from pbr import jit as jt
    expected = np.asarray(pbr.render(small_scene(), spp=2, seed=1, progress=False))
    original = PathIntegrator.sample

    def sample(self, *args, **kwargs):
        table = jt.floats(np.arange(4.0))       # made and freed while the pass is traced
        out = original(self, *args, **kwargs)
        del table
        return out

    monkeypatch.setattr(PathIntegrator, "sample", sample)
    scene = small_scene()
    got = np.asarray(pbr.render(scene, spp=2, seed=1, progress=False))
    assert np.array_equal(got, expected)
    assert scene.frozen_pass.traced is True
    assert not dr.flag(dr.JitFlag.FreezingScope)


@pytest.mark.parametrize("key,a,b", [("floor.bsdf.reflectance.value", [0.7], [0.4]),
                                     ("light.emitter.radiance.value", [6.5, 5.5, 4.5], [5.5, 4.5, 3.5])])
def test_edits_back_and_forth_render_each_edit(key, a, b):
    """pbr.traverse edits A, B, A, B: each render equals the first of its value. Dr.Jit 1.5
    replayed the recording of A, made before B's, with wrong inputs (the third image differed
    from the first in about half its pixels, the fourth from the second); an edit now records
    the pass again (Scene.forget_recordings), from the kernel cache."""
    scene = small_scene()
    params = pbr.traverse(scene)
    images = []
    for value in (a, b, a, b):
        params[key] = value
        params.update()
        images.append(pbr.render(scene, spp=16, seed=5).numpy())
    assert np.abs(images[0] - images[1]).max() > 1e-3
    np.testing.assert_array_equal(images[2], images[0])
    np.testing.assert_array_equal(images[3], images[1])
