"""Embree's instances as pbr uses them: the probe of the loaded build (embree_abi.probe_instances)."""
import pytest

from pbr.accel import embree, embree_abi

pytestmark = pytest.mark.skipif(not embree.available()[0],
                                reason=f"Embree unavailable: {embree.available()[1]}")


def test_probe_checks_instances(monkeypatch):
    """The probe passes for every packet width on this Embree; an unchecked version, or a
    transform read in another layout than pbr writes, is refused."""
    libs = embree._require()
    assert libs.instances_refused is None
    for w in embree_abi.WIDTHS:
        layout = embree_abi.probe_layout(libs.embree, libs.device, w)
        embree_abi.probe_instances(libs.embree, libs.device, w, layout)
    layout = embree_abi.probe_layout(libs.embree, libs.device, 8)
    monkeypatch.setattr(embree_abi, "FORMAT_FLOAT3X4_COLUMN_MAJOR", 0x9134)     # row-major
    with pytest.raises(OSError, match="instance hit is not laid out"):
        embree_abi.probe_instances(libs.embree, libs.device, 8, layout)
    monkeypatch.undo()
    monkeypatch.setattr(embree_abi, "INSTANCES_CHECKED", {(4, 3)})
    with pytest.raises(OSError, match=r"Embree 4\.4.*instances have not been checked \(checked: 4\.3\)"):
        embree_abi.probe_instances(libs.embree, libs.device, 8, layout)
