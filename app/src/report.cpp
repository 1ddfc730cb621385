// The end-of-run report: headline numbers per scene read from the scene's summary.json object.
#include "drillsim/app/report.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>

namespace drillsim::app {

namespace {

using Json = nlohmann::ordered_json;

/// A number of the summary, NaN when absent or not a number (null is written for NaN).
double num(const Json& s, const std::string& dotted) {
  const Json* n = &s;
  for (std::size_t start = 0;;) {
    const auto dot = dotted.find('.', start);
    const std::string key = dotted.substr(start, dot == std::string::npos ? dot : dot - start);
    if (!n->is_object()) return std::nan("");
    auto it = n->find(key);
    if (it == n->end()) return std::nan("");
    n = &*it;
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return n->is_number() ? n->get<double>() : std::nan("");
}

bool has(const Json& s, const std::string& dotted) { return std::isfinite(num(s, dotted)); }

std::string str(const Json& s, const std::string& key) {
  auto it = s.find(key);
  return it != s.end() && it->is_string() ? it->get<std::string>() : std::string();
}

/// 3 significant digits, no exponent for everyday magnitudes: 8.6, 0.0025, 1.23e+06.
std::string g3(double v) {
  if (!std::isfinite(v)) return "n/a";
  char b[32];
  const double a = std::fabs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e6))
    std::snprintf(b, sizeof b, "%.3g", v);
  else if (a >= 100)
    std::snprintf(b, sizeof b, "%.0f", v);
  else
    std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string pm(double v, double se, double scale = 1.0) {
  if (!std::isfinite(se) || se == 0) return g3(v * scale);
  return g3(v * scale) + " ± " + g3(se * scale);
}

std::string pct(double share) { return g3(100.0 * share) + " %"; }

std::string point_text(double rpm, double wob_N) { return g3(rpm) + " rpm / " + g3(wob_N / 1e3) + " kN"; }

using Lines = std::vector<std::string>;

Lines string_modes(const Json& s) {
  Lines l;
  if (has(s, "torsion_first_Hz"))
    l.push_back("first torsional mode " + g3(num(s, "torsion_first_Hz")) + " Hz, first axial " +
                g3(num(s, "axial_first_Hz")) + " Hz (" + g3(num(s, "nodes")) + " nodes, " +
                g3(num(s, "length_m")) + " m)");
  return l;
}

Lines string_stability(const Json& s) {
  Lines l;
  if (has(s, "point.max_growth_rate_1_s")) {
    const bool stable = s["point"].value("stable", true);
    const double g = num(s, "point.max_growth_rate_1_s");
    std::string t = "at " + point_text(num(s, "point.rpm"), num(s, "point.wob_N")) + ": " +
                    (stable ? "stable" : "UNSTABLE") + ", least-stable mode " +
                    g3(num(s, "point.frequency_Hz")) + " Hz " + (g > 0 ? "grows" : "decays") + " at " +
                    g3(std::fabs(g)) + " 1/s";
    const std::string um = str(s["point"], "unstable_modes");
    if (!um.empty() && um != "none") t += "; unstable modes: " + um;
    l.push_back(t);
    std::string slope = "torque slope dTOB/dOmega " +
                        pm(num(s, "point.torque_slope_N_m_s"), num(s, "point.slope_se_N_m_s")) + " N m s";
    if (has(s, "point.p_unstable") && num(s, "point.slope_se_N_m_s") > 0)
      slope += ", critical " + g3(num(s, "point.critical_slope_N_m_s")) + " N m s: P(unstable) " +
               g3(num(s, "point.p_unstable"));
    l.push_back(slope);
  }
  if (has(s, "map.points")) {
    std::string t = "map of " + g3(num(s, "map.points")) + " points: " + pct(num(s, "map.unstable_fraction")) +
                    " unstable";
    if (has(s, "map.p_unstable_max") && num(s, "point.slope_se_N_m_s") > 0)
      t += ", P(unstable) up to " + g3(num(s, "map.p_unstable_max")) + " (mean " +
           g3(num(s, "map.p_unstable_mean")) + ")";
    l.push_back(t);
  }
  return l;
}

Lines string_time(const Json& s) {
  Lines l;
  if (!has(s, "simulated_s")) return l;
  // Below 0.1 rpm the "dominant frequency" is that of a decayed kick or of numerical noise.
  constexpr double kOscillating_rpm = 0.1;
  const double amp = num(s, "amplitude_rpm");
  if (has(s, "growth_rate_fit_1_s") || amp >= kOscillating_rpm)
    l.push_back(g3(num(s, "simulated_s")) + " s simulated: bit speed oscillates at " +
                g3(num(s, "dominant_frequency_Hz")) + " Hz with amplitude " + g3(amp) + " rpm, stick fraction " +
                g3(num(s, "stick_fraction")));
  else
    l.push_back(g3(num(s, "simulated_s")) + " s simulated: no sustained oscillation (bit speed amplitude " + g3(amp) +
                " rpm)");
  std::string g = "growth rate " +
                  (has(s, "growth_rate_fit_1_s") ? "fitted " + g3(num(s, "growth_rate_fit_1_s")) + " 1/s"
                                                 : std::string("not fitted (no growing oscillation)")) +
                  ", predicted " + g3(num(s, "growth_rate_predicted_1_s")) + " 1/s; " +
                  g3(num(s, "steps")) + " steps (" + str(s, "method") + ")";
  l.push_back(g);
  return l;
}

Lines torque_curve(const Json& s) {
  Lines l;
  if (has(s, "tob_N_m")) {
    std::string t = "at " + point_text(num(s, "point_rpm"), num(s, "point_wob_N")) + ": TOB " +
                    pm(num(s, "tob_N_m"), num(s, "tob_se_N_m"), 1e-3) + " kN m, dTOB/dOmega " +
                    pm(num(s, "slope_N_m_s"), num(s, "slope_se_N_m_s")) + " N m s";
    if (has(s, "coverage_outside_map"))
      t += ", " + pct(num(s, "coverage_outside_map")) + " of the torque outside the map's data";
    l.push_back(t);
  }
  if (has(s, "points"))
    l.push_back(g3(num(s, "points")) + " curve points: slope " + g3(num(s, "slope_min_N_m_s")) + " … " +
                g3(num(s, "slope_max_N_m_s")) + " N m s, falling over " + pct(num(s, "falling_fraction")));
  return l;
}

Lines bit_compare(const Json& s) {
  Lines l;
  for (auto it = s.begin(); it != s.end(); ++it) {
    const Json& b = it.value();
    if (!b.is_object()) continue;
    if (has(b, "stable_fraction")) {
      std::string t = it.key() + ": stable over " + pct(num(b, "stable_fraction")) + " of the window";
      if (has(b, "expected_stable_area_rpm_kN"))
        t += ", expected stable area " + g3(num(b, "expected_stable_area_rpm_kN")) + " rpm kN (95 %: " +
             g3(num(b, "stable_area_lo_rpm_kN")) + " … " + g3(num(b, "stable_area_hi_rpm_kN")) + ")";
      if (has(b, "p_unstable_at_point")) t += ", P(unstable) at the point " + g3(num(b, "p_unstable_at_point"));
      if (has(b, "hfto_amplitude_rpm")) t += ", HFTO amplitude " + g3(num(b, "hfto_amplitude_rpm")) + " rpm";
      l.push_back(t);
    } else if (has(b, "p_more_stable")) {
      l.push_back(it.key() + ": P(first has the larger stable area) " + g3(num(b, "p_more_stable")) +
                  ", area difference " + g3(num(b, "stable_area_diff_rpm_kN")) + " rpm kN (95 %: " +
                  g3(num(b, "stable_area_diff_lo_rpm_kN")) + " … " + g3(num(b, "stable_area_diff_hi_rpm_kN")) + ")");
    }
  }
  return l;
}

Lines force_map(const Json& s) {
  Lines l;
  if (!has(s, "points")) return l;
  std::string t = g3(num(s, "points_done")) + " of " + g3(num(s, "points")) + " points (" +
                  g3(num(s, "points_run_now")) + " run now, " + g3(num(s, "points_from_file")) + " from earlier runs)";
  if (has(s, "max_relative_se")) t += ", largest relative SE " + pct(num(s, "max_relative_se"));
  const std::string f = str(s, "map_file");
  if (!f.empty()) t += (s.value("complete", false) ? "; map " : "; map not complete: ") + f;
  l.push_back(t);
  return l;
}

Lines map_resolution(const Json& s) {
  Lines l;
  if (has(s, "maps"))
    l.push_back(g3(num(s, "maps")) + " maps compared, " + g3(num(s, "maps_failed")) + " failed");
  return l;
}

Lines compression(const Json& s) {
  Lines l;
  if (has(s, "ucs_Pa") || has(s, "youngs_modulus_secant_Pa")) {
    std::string t;
    if (has(s, "ucs_Pa")) t = "UCS " + g3(num(s, "ucs_Pa") / 1e6) + " MPa, ";
    t += "E (secant) " + g3(num(s, "youngs_modulus_secant_Pa") / 1e9) + " GPa, Poisson ratio " +
         g3(num(s, "poisson_ratio"));
    if (s.contains("quasi_static") && s["quasi_static"].is_boolean())
      t += s["quasi_static"].get<bool>() ? ", quasi-static" : ", NOT quasi-static";
    l.push_back(t);
  }
  if (has(s, "cohesion_Pa"))
    l.push_back("Mohr–Coulomb: cohesion " + g3(num(s, "cohesion_Pa") / 1e6) + " MPa, friction angle " +
                g3(num(s, "friction_angle_deg")) + " deg");
  return l;
}

Lines brazilian(const Json& s) {
  Lines l;
  if (!has(s, "tensile_strength_Pa")) return l;
  std::string t = "Brazilian tensile strength " + g3(num(s, "tensile_strength_Pa") / 1e6) + " MPa (peak force " +
                  g3(num(s, "peak_force_N") / 1e3) + " kN per m, D " + g3(num(s, "diameter_m") * 1e3) + " mm)";
  if (s.contains("quasi_static") && s["quasi_static"].is_boolean())
    t += s["quasi_static"].get<bool>() ? ", quasi-static" : ", NOT quasi-static";
  l.push_back(t);
  return l;
}

// A calibration target's display unit from its name: pascals in MPa, or in GPa from 1 GPa on;
// degrees as °.
std::pair<double, std::string> target_unit(const std::string& name, double target) {
  if (name.ends_with("_deg")) return {1.0, "°"};
  if (!name.ends_with("_Pa")) return {1.0, ""};
  return std::fabs(target) >= 1e9 ? std::pair<double, std::string>{1e-9, " GPa"} : std::pair<double, std::string>{1e-6, " MPa"};
}

Lines calibrate(const Json& s) {
  Lines l;
  if (!has(s, "evaluations")) return l;
  l.push_back(g3(num(s, "evaluations")) + " evaluations (" + g3(num(s, "specimens_per_evaluation")) +
              " specimens each), " + str(s, "optimizer_result") +
              (s.value("converged", false) ? ": every target within its tolerance" : ": NOT every target within its tolerance"));
  if (s.contains("targets") && s["targets"].is_array())
    for (const Json& t : s["targets"]) {
      if (!t.is_object() || !t.contains("name")) continue;
      const double a = t["achieved"].is_number() ? t["achieved"].get<double>() : std::nan("");
      const double se = t["se"].is_number() ? t["se"].get<double>() : std::nan("");
      const std::string name = t["name"].get<std::string>();
      const double target = t["target"].get<double>();
      const auto [k, unit] = target_unit(name, target);
      const std::string at = t.contains("confinement_Pa") && t["confinement_Pa"].is_number()
                                 ? " at σ3 = " + g3(t["confinement_Pa"].get<double>() * 1e-6) + " MPa"
                                 : std::string();
      l.push_back(name.substr(0, name.size() - (unit.empty() ? 0 : unit == "°" ? 4 : 3)) + at + " " + pm(a, se, k) +
                  unit + " (target " +
                  g3(target * k) + " ± " + g3(t["tolerance"].get<double>() * k) + unit +
                  (t.value("within_tolerance", false) ? ", met)" : ", NOT met)"));
    }
  return l;
}

Lines dem_cut(const Json& s) {
  Lines l;
  if (!has(s, "ft_mean_N_m")) return l;
  l.push_back("Ft " + pm(num(s, "ft_mean_N_m"), num(s, "ft_mean_N_m_se")) + " N/m, Fn " +
              pm(num(s, "fn_mean_N_m"), num(s, "fn_mean_N_m_se")) + " N/m at " + g3(num(s, "speed_m_s")) +
              " m/s, depth " + g3(num(s, "doc_m") * 1e3) + " mm; specific energy " +
              pm(num(s, "specific_energy_Pa"), num(s, "specific_energy_Pa_se"), 1e-6) + " MPa");
  const bool usable = s.value("window_usable", false), settled = s.value("window_settled", false);
  l.push_back("steady window " + g3(num(s, "window_start_m") * 1e3) + "–" + g3(num(s, "window_end_m") * 1e3) +
              " mm of " + g3(num(s, "travel_m") * 1e3) + " mm travel: " +
              (usable ? (settled ? "settled" : "NOT settled (its halves disagree)") : "too short to use"));
  return l;
}

Lines dem_cut_series(const Json& s) {
  Lines l;
  if (has(s, "points"))
    l.push_back(g3(num(s, "points_done")) + " of " + g3(num(s, "points")) + " cuts done (" +
                g3(num(s, "points_failed")) + " failed)");
  if (s.contains("groups") && s["groups"].is_object())
    for (auto g = s["groups"].begin(); g != s["groups"].end(); ++g) {
      std::string t;
      for (auto q = g.value().begin(); q != g.value().end(); ++q)
        if (q.value().is_object() && q.value().contains("verdict"))
          t += (t.empty() ? "" : "; ") + q.key() + " " + str(q.value(), "verdict") + " (" +
               pm(num(q.value(), "rel_change"), num(q.value(), "rel_change_se"), 100.0) + " %)";
      if (!t.empty()) l.push_back("group " + g.key() + ": " + t);
    }
  return l;
}

Lines cutter_test(const Json& s) {
  Lines l;
  if (has(s, "tests")) l.push_back(g3(num(s, "tests")) + " tests evaluated");
  if (s.contains("rate") && s["rate"].is_object() && has(s["rate"], "specific_energy_Pa_per_ln_rpm"))
    l.push_back("rate effect: dSE/dln(rpm) " + pm(num(s["rate"], "specific_energy_Pa_per_ln_rpm"), std::nan("")) +
                " Pa (95 % CI " + g3(num(s["rate"], "specific_energy_Pa_per_ln_rpm_ci")) + ")");
  return l;
}

Lines cosim(const Json& s) {
  Lines l;
  if (!has(s, "intervals")) return l;
  l.push_back(g3(num(s, "cutters")) + " live " + str(s, "cutter") + " cutter(s), " + g3(num(s, "intervals")) +
              " intervals of " + g3(num(s, "coupling_interval_s") * 1e3) + " ms (" + str(s, "scheme") + "): " +
              g3(num(s, "simulated_s") * 1e3) + " ms simulated, mean TOB " + g3(num(s, "tob_mean_N_m") * 1e-3) +
              " kN m");
  l.push_back("energy balance error " + pct(num(s, "energy_balance_rel_error")) + "; " +
              g3(num(s, "wall_s_per_simulated_ms")) + " s per simulated ms, " + g3(num(s, "dem_steps")) + " DEM steps");
  if (has(s, "checkpoints_written") && num(s, "checkpoints_written") > 0)
    l.push_back((has(s, "resumed_from_intervals") && num(s, "resumed_from_intervals") > 0
                     ? "resumed from a checkpoint at interval " + g3(num(s, "resumed_from_intervals")) + "; "
                     : std::string()) +
                "checkpoint (" + g3(num(s, "checkpoint_bytes") * 1e-6) + " MB) in OUT/cosim.checkpoint: a rerun into OUT continues");
  return l;
}

}  // namespace

std::vector<std::string> scene_headlines(const std::string& scene, const std::string& text) {
  Json s;
  try {
    s = Json::parse(text);
  } catch (const std::exception&) {
    return {};
  }
  static const std::map<std::string, std::function<Lines(const Json&)>> by_scene = {
      {"string_modes", string_modes},   {"string_stability", string_stability},
      {"string_time", string_time},     {"torque_curve", torque_curve},
      {"bit_compare", bit_compare},     {"force_map", force_map},
      {"map_resolution", map_resolution}, {"dem_ucs", compression},
      {"dem_biaxial", compression},     {"dem_cut", dem_cut},
      {"dem_cut_series", dem_cut_series}, {"cutter_test", cutter_test},
      {"cosim", cosim},                 {"dem_brazilian", brazilian},
      {"dem_calibrate", calibrate}};
  auto it = by_scene.find(scene);
  if (it == by_scene.end() || !s.is_object()) return {};
  return it->second(s);
}

std::string format_report(const RunReport& r) {
  std::string out = r.status_line + "\n";
  Json all = Json::object();
  try {
    all = Json::parse(r.summary_json);
  } catch (const std::exception&) {
  }
  for (const std::string& scene : r.scenes) {
    auto it = all.find(scene);
    if (it == all.end()) continue;
    for (const std::string& line : scene_headlines(scene, it->dump())) out += "  " + scene + ": " + line + "\n";
  }
  if (!r.warnings.empty()) {
    constexpr std::size_t kShown = 20;  // the rest are in summary.json and the scenes' /warnings
    out += "warnings (" + std::to_string(r.warnings.size()) + "):\n";
    for (std::size_t i = 0; i < r.warnings.size() && i < kShown; ++i)
      out += "  " + r.warnings[i].scene + ": " + r.warnings[i].text + "\n";
    if (r.warnings.size() > kShown)
      out += "  … and " + std::to_string(r.warnings.size() - kShown) +
             " more (summary.json, /<scene>/warnings in the HDF5 file)\n";
  }
  if (!r.files.empty()) {
    out += "files:";
    for (const std::string& f : r.files) out += " " + f;
    out += "\n";
  }
  if (!r.plot_hint.empty()) out += "plots: " + r.plot_hint + "\n";
  return out;
}

}  // namespace drillsim::app
