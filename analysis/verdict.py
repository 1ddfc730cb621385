#!/usr/bin/env python3
"""Print the stability verdict of drillsim runs in words (from their summary.json).

Usage: /usr/bin/python3 analysis/verdict.py OUT [OUT ...]

For string_stability: the operating point's growth rate and frequency, the torque slope with its
standard error, the probability that the point is unstable given the force map's errors
(docs/COUPLING.md, "Errors through the chain"), the map's share of bit torque from outside the
force map, and the window's p_unstable range. For string_time: the dominant frequency, the
fitted growth and the amplitude reached. Exit 2 when a directory has no summary.json.
"""
import json
import math
import os
import sys


# Below this the time run has no oscillation to speak of (the end-of-run report uses the same).
OSCILLATING_RPM = 0.1


def num(x, fmt="%.3g"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return fmt % x


def verdict_lines(summary):
    out = []
    st = summary.get("string_stability")
    if isinstance(st, dict) and isinstance(st.get("point"), dict):
        p = st["point"]
        rpm, wob = p.get("rpm"), p.get("wob_N")
        head = "at %s rpm / %s kN" % (num(rpm, "%g"), num(wob / 1e3 if wob is not None else None, "%g"))
        g, f = p.get("max_growth_rate_1_s"), p.get("frequency_Hz")
        state = "UNSTABLE" if p.get("stable") in ("no", False) else "stable"
        out.append("%s the nominal model is %s: largest growth rate %s 1/s at %s Hz" % (head, state, num(g), num(f)))
        s, se = p.get("torque_slope_N_m_s"), p.get("slope_se_N_m_s")
        model = st.get("error_model", "")
        if se:
            out.append("  bit torque slope dTOB/dOmega = %s +- %s N m s (1 SE, %s errors of the force map)" %
                       (num(s, "%.4g"), num(se, "%.3g"), model))
            pu = p.get("p_unstable")
            word = "unstable" if pu is not None and pu > 0.95 else "stable" if pu is not None and pu < 0.05 else \
                "undecided (the map's errors do not decide it)"
            out.append("  P(unstable) = %s (critical slope %s N m s): %s" %
                       (num(pu, "%.3f"), num(p.get("critical_slope_N_m_s"), "%.4g"), word))
        elif s is not None:
            out.append("  bit torque slope dTOB/dOmega = %s N m s (%s: no error carried)" % (num(s, "%.4g"), model or "exact law"))
        cov = p.get("coverage_outside_map")
        if cov:
            out.append("  %s %% of the bit torque comes from cutters outside the force map's data" % num(100 * cov, "%.3g"))
        mp = st.get("map")
        if isinstance(mp, dict) and "p_unstable_max" in mp:
            out.append("  over the RPM x WOB window: P(unstable) up to %s, mean %s; nominal unstable fraction %s" %
                       (num(mp.get("p_unstable_max"), "%.2f"), num(mp.get("p_unstable_mean"), "%.2f"),
                        num(mp.get("unstable_fraction"), "%.2f")))
    tm = summary.get("string_time")
    if isinstance(tm, dict) and "dominant_frequency_Hz" in tm:
        amp = tm.get("amplitude_rpm")
        if tm.get("growth_rate_fit_1_s") is None and isinstance(amp, (int, float)) and amp < OSCILLATING_RPM:
            # The "dominant frequency" of a decayed kick is noise: not reported.
            out.append("time run: the kick decays, no sustained oscillation (bit speed amplitude %s rpm "
                       "in the analysis window; predicted growth %s 1/s)" %
                       (num(amp), num(tm.get("growth_rate_predicted_1_s"))))
        else:
            out.append("time run: the bit speed oscillates at %s Hz with amplitude %s rpm, growth fitted %s 1/s "
                       "(predicted %s)" %
                       (num(tm.get("dominant_frequency_Hz")), num(amp), num(tm.get("growth_rate_fit_1_s")),
                        num(tm.get("growth_rate_predicted_1_s"))))
    return out


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    for d in argv:
        path = os.path.join(d, "summary.json")
        try:
            with open(path) as f:
                s = json.load(f)
        except (OSError, ValueError) as e:
            print("verdict: %s: %s" % (path, e), file=sys.stderr)
            return 2
        title = s.get("title") or s.get("case") or d
        print("== %s" % title)
        for line in verdict_lines(s) or ["(no string_stability or string_time results)"]:
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
