#!/usr/bin/python3
"""Write the synthetic single-cutter records used by cases/cutter_test_synthetic.toml.

usage: /usr/bin/python3 analysis/make_synthetic_cutter_records.py [OUT_DIR]   (default cases/data)

Four tests at 30, 60, 90 and 120 rpm in the setting of the seed paper (section 2: 16 mm cutter,
0.016 in 45 deg chamfer, 20 deg back rake) with a known answer:

* constant depth of cut per revolution (the cutter moves down at doc * rpm / 60),
* drilling strength rising linearly with speed, DS = 150 MPa (1 + 0.25 (rpm / 60 - 1)),
  specific energy constant at 120 MPa (rate hardening of the axial force only, Fig. 4),
* forces F = k A(t) (1 + rock heterogeneity) + white Gaussian noise, with A(t) the area cut
  between the cutter outline and the groove of the previous revolution.

For a 45 deg chamfer at 20 deg back rake the lower outline of the cutter is the ellipse of its
rim (semi-axes r and r cos(back rake); docs/CUTTER_TEST.md), so A = S(H) - S(H - doc) with the
closed-form elliptic segment S: an independent check of drillsim's numerical geometry.
The heterogeneity (3 % rms, correlated over 1/10 revolution) is common to Fn and Ft.

Deterministic (fixed seeds): rerunning reproduces the committed files byte for byte.
"""

import math
import os
import sys

import numpy as np

R = 0.008                    # cutter radius [m]
BACK_RAKE = math.radians(20.0)
DOC = 0.5e-3                 # depth of cut per revolution [m]
DS60, BETA, SE = 150e6, 0.25, 120e6   # [Pa], [-], [Pa]
FS = 150.0                   # sampling rate [Hz]
REVS = 7.0                   # revolutions recorded from the first contact
NOISE_N = 20.0               # white noise sd on Fn and Ft [N]; Fr gets half
HETERO = 0.03                # rms of the rock heterogeneity factor
RPMS = (30, 60, 90, 120)


def drilling_strength(rpm):
    return DS60 * (1.0 + BETA * (rpm / 60.0 - 1.0))


def segment(h):
    """Area of the elliptic segment of depth h (semi-axes R laterally, R cos(rake) vertically)."""
    a, b = R, R * math.cos(BACK_RAKE)
    h = np.clip(h, 0.0, 2 * b)
    c = b - h
    return a / b * (b * b * np.arccos(c / b) - c * np.sqrt(np.maximum(0.0, 2 * b * h - h * h)))


def record(rpm, seed):
    rng = np.random.default_rng(seed)
    rev_s = 60.0 / rpm
    n = int(round(REVS * rev_s * FS)) + 1
    t = np.arange(n) / FS
    turns = t / rev_s
    depth = DOC * turns                       # penetration below the original surface
    groove = np.maximum(0.0, depth - DOC)     # the previous revolution at the same angle
    aoc = segment(depth) - segment(groove)
    # Heterogeneity: moving average of white noise over 1/10 revolution, scaled to HETERO rms.
    w = max(3, int(round(0.1 * rev_s * FS)))
    het = np.convolve(rng.standard_normal(n + w), np.ones(w) / w, mode="valid")[:n]
    het -= het.mean()                                      # zero-mean: the answer is exact
    het *= HETERO / het.std()
    fn = drilling_strength(rpm) * aoc * (1 + het) + NOISE_N * rng.standard_normal(n)
    ft = SE * aoc * (1 + het) + NOISE_N * rng.standard_normal(n)
    fr = 0.1 * drilling_strength(rpm) * aoc + 0.5 * NOISE_N * rng.standard_normal(n)
    disp_mm = 1e3 * depth + 0.5e-3 * rng.standard_normal(n)   # 0.5 um LVDT noise
    disp_mm -= disp_mm[0]                                     # reading zeroed at contact
    angle_deg = np.mod(360.0 * turns, 360.0)                  # wrapped encoder angle
    return t, disp_mm, angle_deg, fn, ft, fr


def main(argv):
    here = os.path.dirname(os.path.abspath(__file__))
    out = argv[1] if len(argv) > 1 else os.path.normpath(os.path.join(here, "..", "cases", "data"))
    os.makedirs(out, exist_ok=True)
    for k, rpm in enumerate(RPMS):
        t, d, a, fn, ft, fr = record(rpm, 1000 + k)
        path = os.path.join(out, "cutter_test_%03drpm.csv" % rpm)
        with open(path, "w", newline="\n") as f:
            f.write("# synthetic single-cutter test at %d rpm: DS %.1f MPa, SE %.1f MPa, "
                    "doc %.2f mm/rev (analysis/make_synthetic_cutter_records.py)\n"
                    % (rpm, drilling_strength(rpm) / 1e6, SE / 1e6, DOC * 1e3))
            f.write("time_s,displacement_mm,angle_deg,fn_N,ft_N,fr_N\n")
            for row in zip(t, d, a, fn, ft, fr):
                f.write("%.6f,%.5f,%.3f,%.2f,%.2f,%.2f\n" % row)
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
