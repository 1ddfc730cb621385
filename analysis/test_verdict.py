#!/usr/bin/env python3
"""Self-test of analysis/verdict.py on synthetic summary.json files (run with /usr/bin/python3)."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import verdict  # noqa: E402


def summary(p_unstable, se=500.0):
    return {"title": "t", "string_stability": {
        "error_model": "sampled",
        "point": {"rpm": 120.0, "wob_N": 100e3, "max_growth_rate_1_s": -0.5, "frequency_Hz": 0.36, "stable": True,
                  "torque_slope_N_m_s": -13.0, "slope_se_N_m_s": se, "p_unstable": p_unstable,
                  "critical_slope_N_m_s": -240.0, "coverage_outside_map": 0.02},
        "map": {"p_unstable_max": 0.46, "p_unstable_mean": 0.26, "unstable_fraction": 0.0}}}


class VerdictTest(unittest.TestCase):
    def test_words_follow_the_probability(self):
        self.assertIn("undecided", "\n".join(verdict.verdict_lines(summary(0.34))))
        self.assertIn(": stable", "\n".join(verdict.verdict_lines(summary(0.01))))
        self.assertIn(": unstable", "\n".join(verdict.verdict_lines(summary(0.99))))
        text = "\n".join(verdict.verdict_lines(summary(0.34)))
        self.assertIn("-13 +- 500 N m s", text)
        self.assertIn("2 % of the bit torque", text)
        self.assertIn("up to 0.46", text)

    def test_time_run_oscillation_or_decay(self):
        s = summary(0.01)
        s["string_time"] = {"dominant_frequency_Hz": 0.61, "amplitude_rpm": 0.035, "growth_rate_fit_1_s": None,
                            "growth_rate_predicted_1_s": -0.6}
        text = "\n".join(verdict.verdict_lines(s))
        self.assertIn("no sustained oscillation", text)
        self.assertNotIn("0.61 Hz", text)  # the frequency of a decayed kick is noise
        s["string_time"].update({"dominant_frequency_Hz": 62.0, "amplitude_rpm": 58.2, "growth_rate_fit_1_s": 3.11})
        self.assertIn("oscillates at 62 Hz with amplitude 58.2 rpm", "\n".join(verdict.verdict_lines(s)))

    def test_exact_law_and_missing_file(self):
        s = summary(1.0, se=0.0)
        self.assertIn("no error carried", "\n".join(verdict.verdict_lines(s)))
        with tempfile.TemporaryDirectory() as d:
            r = subprocess.run([sys.executable, os.path.join(HERE, "verdict.py"), d], capture_output=True, text=True)
            self.assertEqual(r.returncode, 2)
            with open(os.path.join(d, "summary.json"), "w") as f:
                json.dump(summary(0.5), f)
            r = subprocess.run([sys.executable, os.path.join(HERE, "verdict.py"), d], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0)
            self.assertIn("P(unstable) = 0.500", r.stdout)


if __name__ == "__main__":
    unittest.main()
