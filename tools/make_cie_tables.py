"""Writes the CIE tables pbr reads at run time (pbr/color.py) from colour-science, a test
dependency; run by hand: ``python tools/make_cie_tables.py``.

pbr/data/cie_5nm.csv, every 5 nm from 360 to 830 nm (95 rows), as Mitsuba tabulates them:
  x̄, ȳ, z̄ of the CIE 1931 2° standard observer;
  D65, the CIE standard illuminant (colour's table stops at 780 nm; beyond it, the CIE
       daylight model at D65's chromaticity, which reproduces the standard's table).
pbr/data/cie_photopic_1nm.csv, every 1 nm from 360 to 830 nm: V, the CIE 1924 photopic
  luminous efficiency function.
Values are written with 10 significant digits (the tables have at most 7).
"""
import warnings
from pathlib import Path

import numpy as np

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import colour
    from colour.colorimetry import sd_CIE_illuminant_D_series
    from colour.temperature import CCT_to_xy_CIE_D

DATA = Path(__file__).resolve().parent.parent / "pbr" / "data"


def main():
    wl = np.linspace(360.0, 830.0, 95)
    xyz = np.asarray(colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"][wl])
    d65_table = colour.SDS_ILLUMINANTS["D65"]
    d65_model = sd_CIE_illuminant_D_series(CCT_to_xy_CIE_D(6500.0 * 1.4388 / 1.4380))
    d65 = np.where(wl <= d65_table.wavelengths[-1],
                   d65_table[np.minimum(wl, d65_table.wavelengths[-1])], d65_model[wl])
    np.savetxt(DATA / "cie_5nm.csv", np.column_stack([wl, xyz, d65]), delimiter=",",
               header="wavelength_nm,x_bar,y_bar,z_bar,d65", comments="", fmt=["%.0f"] + ["%.10g"] * 4)
    v = colour.colorimetry.SDS_LEFS_PHOTOPIC["CIE 1924 Photopic Standard Observer"]
    assert v.wavelengths[0] == 360 and v.wavelengths[-1] == 830 and len(v.wavelengths) == 471
    np.savetxt(DATA / "cie_photopic_1nm.csv", np.column_stack([v.wavelengths, v.values]), delimiter=",",
               header="wavelength_nm,v_photopic", comments="", fmt=["%.0f", "%.10g"])


if __name__ == "__main__":
    main()
