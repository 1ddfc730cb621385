#!/usr/bin/python3
"""Verification c of the inline co-simulation (docs/COUPLING.md section 10): the HFTO string with
live DEM cutters (cases/studies/cosim_hfto.toml) against the same string on the force map those
cutters' rock made (cases/studies/cosim_hfto_map.toml).

usage: /usr/bin/python3 analysis/cosim_hfto.py INLINE_RUN_DIR MAP_RUN_DIR [--mode-hz F] [--json FILE]

For both runs, from the bit speed (inline: per coupling interval; map: the time run's samples):
  frequency  dominant frequency of the bit-speed oscillation in 10 Hz .. Nyquist [Hz]
             (Hann-windowed spectrum, parabolic peak), and the one near --mode-hz (default: the
             map run's dominant frequency, the BHA mode of HFTO on this string);
  growth     slope of log|analytic signal| of the bit speed band-passed +-15 % around that
             mode, fitted between 15 % and 85 % of the run (the filter rings at the ends) [1/s]
             (negative: decays);
  amplitude  of that band-passed bit speed over 65-85 % of the run [rpm] (sqrt(2) x RMS).
And, for the inline run, the DEM force noise: the power spectral density of the cutters' TOB
(interval means, Welch with linear detrend, 8 segments) at the mode and at each torsional mode
above 10 Hz with a bit amplitude of at least half the largest there, with the TOB's mean and
standard deviation.
Exit codes: 0 ok, 2 a run is missing or too short.
"""

import argparse
import json
import sys

import numpy as np

try:
    import h5py
    from scipy.signal import butter, hilbert, sosfiltfilt, welch
except ImportError:  # pragma: no cover
    sys.stderr.write("cosim_hfto.py: needs h5py and scipy; run it with /usr/bin/python3\n")
    sys.exit(2)

from runfiles import columns, find_h5

RPM = 60.0 / (2 * np.pi)


def fail(msg):
    sys.stderr.write("cosim_hfto.py: " + msg + "\n")
    sys.exit(2)


def bit_speed(f):
    if "cosim/series" in f:
        s = columns(f["cosim/series"])
        return s["t_s"], s["omega_bit_rad_s"], s
    if "string_time/series" in f:
        s = columns(f["string_time/series"])
        return s["t_s"], s["omega_bit_rad_s"], s
    fail("%s has neither /cosim/series nor /string_time/series" % f.filename)


def modes(f):
    if "string_modes/torsion/frequency_Hz" not in f:
        return np.zeros(0), np.zeros(0)
    fr = f["string_modes/torsion/frequency_Hz"][()]
    amp = np.abs(f["string_modes/torsion/bit_amplitude"][()]) if "string_modes/torsion/bit_amplitude" in f else np.ones_like(fr)
    return fr, amp


def peak(freq, p, lo, hi):
    m = (freq >= lo) & (freq <= hi)
    if m.sum() < 3:
        return float("nan")
    i = np.flatnonzero(m)[np.argmax(p[m])]
    if 0 < i < len(p) - 1 and p[i - 1] > 0 and p[i + 1] > 0:
        a, b, c = np.log(p[i - 1]), np.log(p[i]), np.log(p[i + 1])
        d = 0.5 * (a - c) / (a - 2 * b + c) if a - 2 * b + c != 0 else 0.0
        return float(freq[i] + d * (freq[1] - freq[0]))
    return float(freq[i])


def measure(t, w, f_mode):
    dt = float(np.median(np.diff(t)))
    fs = 1.0 / dt
    x = w - np.mean(w)
    n = len(x)
    spec = np.abs(np.fft.rfft(x * np.hanning(n))) ** 2
    freq = np.fft.rfftfreq(n, dt)
    out = {"samples": n, "duration_s": float(t[-1] - t[0]), "sample_rate_Hz": fs,
           "dominant_frequency_Hz": peak(freq, spec, 10.0, 0.5 * fs),
           "mean_bit_rpm": float(np.mean(w) * RPM)}
    lo, hi = 0.85 * f_mode, min(1.15 * f_mode, 0.45 * fs)
    out["mode_frequency_Hz"] = peak(freq, spec, lo, hi)
    if n < 64 or hi <= lo:
        return out
    sos = butter(4, [lo, hi], btype="band", fs=fs, output="sos")
    y = sosfiltfilt(sos, x)
    env = np.abs(hilbert(y))
    # The band-pass and the analytic signal ring at both ends: fit between 15 % and 85 %.
    k0, k9 = int(0.15 * n), int(0.85 * n)
    tt, ee = t[k0:k9], env[k0:k9]
    ok = ee > 0
    out["growth_rate_1_s"] = float(np.polyfit(tt[ok], np.log(ee[ok]), 1)[0]) if ok.sum() > 8 else float("nan")
    k1 = int(0.65 * n)
    out["amplitude_rpm"] = float(np.sqrt(2.0) * np.sqrt(np.mean(y[k1:k9] ** 2)) * RPM)
    return out


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("inline_run")
    ap.add_argument("map_run")
    ap.add_argument("--mode-hz", type=float, default=0.0)
    ap.add_argument("--json", default="")
    a = ap.parse_args(argv)
    paths = [find_h5(a.inline_run), find_h5(a.map_run)]
    for d, p in zip((a.inline_run, a.map_run), paths):
        if p is None:
            fail("no finished run in %s (no .h5)" % d)
    fi, fm = (h5py.File(p, "r") for p in paths)
    fr, amp = modes(fm)
    if fr.size == 0:
        fr, amp = modes(fi)
    ti, wi, si = bit_speed(fi)
    tm, wm, _ = bit_speed(fm)
    f_mode = a.mode_hz if a.mode_hz > 0 else measure(tm, wm, 62.0)["dominant_frequency_Hz"]
    if len(ti) < 32:
        fail("the inline run has %d intervals: too short" % len(ti))
    res = {"mode_Hz": f_mode, "inline": measure(ti, wi, f_mode), "map": measure(tm, wm, f_mode)}
    # DEM force noise at the string's modes.
    tob = si["tob_cutters_N_m"]
    tob = tob[np.isfinite(tob)]
    fs = res["inline"]["sample_rate_Hz"]
    nseg = max(32, len(tob) // 8)
    fq, psd = welch(tob, fs=fs, nperseg=min(nseg, len(tob)), detrend="linear")
    band = (fr > 10.0) & (fr < 0.5 * fs)
    sel = band & (amp >= 0.5 * np.max(amp[band])) if band.any() else band
    res["dem_tob"] = {"mean_N_m": float(np.mean(tob)), "sd_N_m": float(np.std(tob)),
                      "psd_at_mode_N2m2_per_Hz": float(np.interp(f_mode, fq, psd)),
                      "psd_median_N2m2_per_Hz": float(np.median(psd[1:])) if len(psd) > 1 else float("nan"),
                      "psd_resolution_Hz": float(fq[1] - fq[0]) if len(fq) > 1 else float("nan"),
                      "at_modes": [{"mode_Hz": float(f), "bit_amplitude": float(b),
                                    "psd_N2m2_per_Hz": float(np.interp(f, fq, psd))}
                                   for f, b in zip(fr[sel], amp[sel])]}
    print("HFTO mode %.2f Hz                 inline DEM      map" % f_mode)
    for k, fmt in [("duration_s", "%.4g"), ("mean_bit_rpm", "%.4g"), ("dominant_frequency_Hz", "%.4g"),
                   ("mode_frequency_Hz", "%.4g"), ("growth_rate_1_s", "%.3g"), ("amplitude_rpm", "%.3g")]:
        print("  %-28s %12s %12s" % (k, fmt % res["inline"].get(k, float("nan")), fmt % res["map"].get(k, float("nan"))))
    d = res["dem_tob"]
    print("DEM TOB (interval means): mean %.4g N m, sd %.3g N m; PSD (resolution %.3g Hz): %.3g (N m)^2/Hz at %.2f Hz, "
          "median over 0..Nyquist %.3g; at the string's modes:"
          % (d["mean_N_m"], d["sd_N_m"], d["psd_resolution_Hz"], d["psd_at_mode_N2m2_per_Hz"], f_mode,
             d["psd_median_N2m2_per_Hz"]))
    for m in d["at_modes"]:
        print("  %8.2f Hz (bit amplitude %.2f): %.3g (N m)^2/Hz" % (m["mode_Hz"], m["bit_amplitude"], m["psd_N2m2_per_Hz"]))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
