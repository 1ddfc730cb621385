#!/usr/bin/env python3
"""Self-test of analysis/cosim_hfto.py: the growth rate, frequency and amplitude it measures on a
synthetic bit speed with known ones (run with /usr/bin/python3)."""
import os
import sys
import unittest

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import cosim_hfto  # noqa: E402


class MeasureTest(unittest.TestCase):
    def run_case(self, sigma, f0, fs, T, a0=0.5, noise=0.0):
        t = np.arange(0.0, T, 1.0 / fs)
        rng = np.random.default_rng(3)
        w = 6.28 + a0 * np.exp(sigma * t) * np.sin(2 * np.pi * f0 * t) + noise * rng.standard_normal(t.size)
        return cosim_hfto.measure(t, w, f0), t, a0 * np.exp(sigma * t)

    def test_growing_and_decaying_modes(self):
        for sigma in (3.0, -5.0):
            m, t, env = self.run_case(sigma, 62.0, 10000.0, 1.0)
            self.assertAlmostEqual(m["growth_rate_1_s"], sigma, delta=0.05 * abs(sigma))
            self.assertAlmostEqual(m["mode_frequency_Hz"], 62.0, delta=0.5)
            self.assertAlmostEqual(m["dominant_frequency_Hz"], 62.0, delta=0.5)
            # sqrt(2) RMS over 65-85 % of the run: the envelope's RMS there.
            k, k9 = int(0.65 * t.size), int(0.85 * t.size)
            self.assertAlmostEqual(m["amplitude_rpm"], np.sqrt(np.mean(env[k:k9] ** 2)) * cosim_hfto.RPM,
                                   delta=0.03 * m["amplitude_rpm"])

    def test_noise_does_not_fake_growth(self):
        # A steady oscillation in white noise at the interval rate of the inline run.
        m, _, _ = self.run_case(0.0, 62.0, 10000.0, 0.5, noise=0.2)
        self.assertLess(abs(m["growth_rate_1_s"]), 0.5)


if __name__ == "__main__":
    unittest.main()
