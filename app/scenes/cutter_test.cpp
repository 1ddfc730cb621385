// Scene cutter_test: evaluation of single-cutter lab tests (seed paper §2, Fig. 3 and 4) from
// recorded force signals to drilling strength, specific energy and aggressiveness vs RPM.
// Case tables → labtest structs, all record checks in validate() (before any output exists),
// then the evaluation (app/labtest) and its HDF5 / summary.json output. docs/CUTTER_TEST.md.
#include "drillsim/app/run.hpp"
#include "drillsim/labtest/analysis.hpp"
#include "drillsim/util/text.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

namespace drillsim::app {

namespace lt = drillsim::labtest;

namespace {

constexpr double kDeg = M_PI / 180.0;
const char* const kTests = "cutter_test.test";

/// Four significant digits: the numbers of this scene's messages and report lines.
std::string num(double v) { return util::format_g(v, 4); }

Table table(std::string path, std::string doc, std::vector<Field> fields, bool array = false,
            std::size_t min_items = 0, std::size_t max_items = 1) {
  return {std::move(path), std::move(doc), array, min_items, max_items, std::move(fields)};
}

void register_tables(SchemaRegistry& r) {
  r.add_table(table(
      "cutter_test", "Single-cutter lab-test evaluation (docs/CUTTER_TEST.md).",
      {real("cutoff_Hz", "Hz", 5.0, 0, 1e6,
            "low-pass cutoff between smoothed force and noise (< Nyquist of every record)", true),
       integer("filter_order", 4, 1, 10,
               "Butterworth order of each pass (run forward and backward: zero phase)"),
       integer("drop_revolutions", 1, 0, 100,
               "revolutions after the first contact left out (depth of cut not yet steady)"),
       integer("blocks_per_revolution", 1, 1, 360,
               "regression points per revolution (block means); 1 averages out effects tied to "
               "the rock angle"),
       choice("model", "proportional", {"proportional", "affine"},
              "proportional: F = k A (DS = Fn/A, SE = Ft/A); affine: F = F0 + k A (k = slopes)"),
       real("confidence", "-", 0.95, 0, 1, "two-sided confidence level of every interval", true,
            true),
       real("normality_alpha", "-", 0.01, 0, 0.5,
            "noise is normal when the Jarque-Bera p-value >= this", true),
       real("tone_alpha", "-", 1e-3, 0, 0.5,
            "false-alarm probability of the spectral-peak (tone) check", true),
       real("tone_min_dB", "dB", 6.0, 0, 100,
            "smallest peak over the local noise floor flagged as a tone"),
       integer("spectrum_segment", 256, 16, 1048576,
               "Welch segment length of the noise spectrum [samples]"),
       real("rpm_tolerance", "-", 0.25, 0, 10,
            "allowed relative difference between the record's mean speed and the test's rpm", true),
       real("reference_rpm", "rev/min", 60.0, 0, 1e4,
            "reference speed of the fitted rate sensitivity (bit_rock.reference_rpm)", true)}));
  r.add_table(table("cutter_test.cutter", "Cutter geometry, common to all tests (no side rake).",
                    {real("diameter_m", "m", 0.016, 0, 0.1, "cutter diameter", true),
                     real("chamfer_m", "m", 0.0004064, 0, 0.01,
                          "radial width of the edge chamfer (0.016 in; 0 = sharp)"),
                     real("chamfer_angle_deg", "deg", 45.0, 0, 90,
                          "chamfer angle from the cutter face", true, true),
                     real("back_rake_deg", "deg", 20.0, 0, 90,
                          "back rake angle (face tilted forward-down)", false, true)}));
  r.add_table(table(
      "cutter_test.columns", "Column names (CSV header or HDF5 datasets) and units of the records.",
      {text("time", "time_s", "time column"),
       choice("time_unit", "s", {"s", "ms"}, "unit of the time column"),
       text("displacement", "displacement_mm", "cutter vertical displacement column"),
       choice("displacement_unit", "mm", {"m", "mm", "um", "in"},
              "unit of the displacement column"),
       choice("displacement_positive", "down", {"down", "up"},
              "direction in which the displacement reading grows"),
       text("rotation", "angle_deg", "rock rotation column: angle (wrapped or not) or speed"),
       choice("rotation_unit", "deg", {"deg", "rad", "rev", "rpm", "rad_s"},
              "deg, rad, rev: rotation angle; rpm, rad_s: rotation speed (integrated)"),
       text("axial", "fn_N", "axial (normal) force column"),
       text("tangential", "ft_N", "tangential (cutting) force column"),
       text("radial", "fr_N", "radial force column (\"\" = not recorded)"),
       choice("force_unit", "N", {"N", "kN", "lbf"}, "unit of the force columns"),
       text("h5_group", "/", "HDF5 records: group holding one 1-D dataset per column")}));
  r.add_table(table(
      kTests, "One item per test record ([[cutter_test.test]]).",
      {text("file", "",
            "record file, .csv/.txt or .h5/.hdf5, relative to the case file (required)"),
       text("label", "", "name in plots and outputs (default: the file name)"),
       real("rpm", "rev/min", 60.0, 0, 1e4, "nominal rock rotation speed (required)", true),
       real("track_radius_m", "m", 0.1, 0, 10, "radius of the cutter track on the rock", true),
       text("rock", "", "rock name, e.g. Danby marble"),
       real("confining_pressure_Pa", "Pa", 0.0, 0, 1e9,
            "confining (bottom-hole) pressure of the test"),
       choice("surface", "first_sample", {"first_sample", "given"},
              "rock surface: at the first sample's displacement, or at surface_displacement_m"),
       real("surface_displacement_m", "m", 0.0, -10, 10,
            "surface = given: displacement reading at first contact, converted to m")},
      true, 1, 99));
  r.add_scene(
      {"cutter_test",
       "Single-cutter lab tests: filtered forces and noise checks, area of cut, drilling strength, "
       "specific energy and aggressiveness per test and their rate sensitivity over RPM.",
       {"cutter_test", "cutter_test.cutter", "cutter_test.columns", kTests}});
}

/// Everything the evaluation needs from the case, checked.
struct Setup {
  lt::AnalysisOptions opt;
  lt::ColumnSpec cols;
  std::optional<lt::CutterProfile> profile;
  double reference_rpm = 60, rpm_tolerance = 0.25;
};

Setup setup(const Case& c) {
  Setup s;
  const CaseTable& ct = c.table("cutter_test");
  s.opt.cutoff_Hz = ct.real("cutoff_Hz");
  s.opt.filter_order = static_cast<int>(ct.integer("filter_order"));
  s.opt.drop_revolutions = static_cast<int>(ct.integer("drop_revolutions"));
  s.opt.blocks_per_revolution = static_cast<int>(ct.integer("blocks_per_revolution"));
  s.opt.through_origin = ct.str("model") == "proportional";
  s.opt.confidence = ct.real("confidence");
  s.opt.normality_alpha = ct.real("normality_alpha");
  s.opt.tone_alpha = ct.real("tone_alpha");
  s.opt.tone_min_dB = ct.real("tone_min_dB");
  s.opt.spectrum_segment = static_cast<int>(ct.integer("spectrum_segment"));
  s.reference_rpm = ct.real("reference_rpm");
  s.rpm_tolerance = ct.real("rpm_tolerance");

  const CaseTable& cu = c.table("cutter_test.cutter");
  lt::CutterGeometry g;
  g.diameter_m = cu.real("diameter_m");
  g.chamfer_width_m = cu.real("chamfer_m");
  g.chamfer_angle_rad = cu.real("chamfer_angle_deg") * kDeg;
  g.back_rake_rad = cu.real("back_rake_deg") * kDeg;
  if (!(g.chamfer_width_m < 0.5 * g.diameter_m))
    cu.fail("chamfer_m", "< diameter_m / 2 = " + num(0.5 * g.diameter_m) + " [m]",
            "chamfer wider than the cutter");
  s.profile.emplace(g);

  const CaseTable& co = c.table("cutter_test.columns");
  s.cols.time = co.str("time");
  s.cols.time_unit = co.str("time_unit");
  s.cols.displacement = co.str("displacement");
  s.cols.displacement_unit = co.str("displacement_unit");
  s.cols.displacement_down = co.str("displacement_positive") == "down";
  s.cols.rotation = co.str("rotation");
  s.cols.rotation_unit = co.str("rotation_unit");
  s.cols.axial = co.str("axial");
  s.cols.tangential = co.str("tangential");
  s.cols.radial = co.str("radial");
  s.cols.force_unit = co.str("force_unit");
  s.cols.h5_group = co.str("h5_group");
  s.cols.field_prefix = "cutter_test.columns";
  for (const char* f : {"time", "displacement", "rotation", "axial", "tangential"})
    if (co.str(f).empty()) co.fail(f, "a column name (only radial may be empty)");
  return s;
}

std::string record_path(const Case& c, const CaseTable& t) {
  namespace fs = std::filesystem;
  const fs::path p(t.str("file"));
  if (p.is_absolute()) return p.string();
  return (fs::path(c.file()).parent_path() / p).lexically_normal().string();
}

std::string label_of(const CaseTable& t) {
  if (!t.str("label").empty()) return t.str("label");
  return std::filesystem::path(t.str("file")).stem().string();
}

/// Read one test's record and check it against the options; every problem is an InputError.
lt::Record load_test(const Case& c, const Setup& s, const CaseTable& t) {
  const auto required = [&](const std::string& name, const std::string& allowed) {
    if (!t.given(name))
      throw InputError(c.file() + ": field '" + t.path() + "." + name + "' is missing: allowed " +
                       allowed + " — required for every [[cutter_test.test]]");
  };
  required("file", "a .csv/.txt or .h5/.hdf5 record, relative to the case file");
  required("rpm", "the nominal rock speed in (0, 10000] [rev/min]");
  if (t.str("file").empty())
    t.fail("file", "a .csv/.txt or .h5/.hdf5 record, relative to the case file");
  lt::SurfaceSpec surf;
  surf.first_sample = t.str("surface") == "first_sample";
  surf.displacement_m = t.real("surface_displacement_m");
  const std::string path = record_path(c, t);
  c.add_input(path);
  lt::Record rec;
  try {
    rec = lt::read_record(path, s.cols, surf);
  } catch (const lt::DataError& e) {
    throw InputError(e.what());
  }
  const CaseTable& ct = c.table("cutter_test");
  const double nyq = 0.5 * rec.sample_rate_Hz;
  if (!(s.opt.cutoff_Hz < nyq))
    ct.fail("cutoff_Hz", "< " + num(nyq) + " [Hz], the Nyquist frequency of " + path +
                             " (sampled at " + num(rec.sample_rate_Hz) + " Hz)");
  const double revs = lt::revolutions_cut(rec, s.opt);
  const double need = lt::required_revolutions(s.opt);
  const std::string rot = "column '" + rec.rotation_column + "' (cutter_test.columns.rotation)";
  if (revs < need - lt::kRevTolerance)
    throw InputError(path + ": " + rot + " covers " + num(revs) +
                     " revolutions after the first contact: allowed at least " + num(need) +
                     " (cutter_test.drop_revolutions = " + std::to_string(s.opt.drop_revolutions) +
                     " dropped, then " + std::to_string(lt::min_blocks(s.opt)) +
                     " regression blocks at " + std::to_string(s.opt.blocks_per_revolution) +
                     " per revolution)");
  const double rpm = t.real("rpm");
  const double t_span = rec.time_s[rec.rows() - 1] - rec.time_s[0];
  const double rpm_rec = rec.angle_rad[rec.rows() - 1] / t_span * 60 / (2 * M_PI);
  if (std::fabs(rpm_rec - rpm) > s.rpm_tolerance * rpm)
    throw InputError(path + ": " + rot + " gives a mean rock speed of " + num(rpm_rec) +
                     " rev/min: allowed within " + num(100 * s.rpm_tolerance) + " % of " +
                     t.path() + ".rpm = " + num(rpm) +
                     " rev/min (cutter_test.rpm_tolerance; check " +
                     "cutter_test.columns.rotation_unit = \"" + s.cols.rotation_unit + "\")");
  const double per_block = rec.sample_rate_Hz * 60 / rpm_rec / s.opt.blocks_per_revolution;
  if (per_block < 4)
    ct.fail("blocks_per_revolution", "<= " + num(std::floor(rec.sample_rate_Hz * 15 / rpm_rec)) +
                                         " for " + path + " (at least 4 samples per block)");
  return rec;
}

void validate(const Case& c) {
  const Setup s = setup(c);
  for (const CaseTable& t : c.array(kTests)) (void)load_test(c, s, t);
}

// ---------------------------------------------------------------------------------------------
// Output

void write_noise(Output& out, const std::string& g, const lt::ChannelNoise& n) {
  const lt::Normality& m = n.normality;
  out.write_scalar(g + "/mean_N", m.mean, "N", "mean of the noise (raw - smoothed)");
  out.write_scalar(g + "/sd_N", m.sd, "N", "standard deviation of the noise");
  out.write_scalar(g + "/skewness", m.skewness, "-", "skewness of the noise");
  out.write_scalar(g + "/excess_kurtosis", m.excess_kurtosis, "-", "excess kurtosis of the noise");
  out.write_scalar(g + "/jarque_bera", m.jarque_bera, "-",
                   "Jarque-Bera statistic n/6 (S^2 + K^2/4)");
  out.write_scalar(g + "/p_value", m.p_value, "-", "Jarque-Bera p-value (chi-square, 2 dof)");
  out.write_int(g + "/normal", n.normal ? 1 : 0, "1: p_value >= normality_alpha");
  out.write(g + "/frequency_Hz", n.psd.frequency_Hz, "Hz", "Welch spectrum frequencies");
  out.write(g + "/psd_N2_Hz", n.psd.psd, "N2/Hz", "one-sided power spectral density of the noise");
  out.write(g + "/floor_N2_Hz", n.tone.floor, "N2/Hz",
            "local noise floor (running median; NaN outside the search band)");
  out.write_int(g + "/segments", n.psd.segments, "Welch segments averaged");
  out.write_scalar(g + "/dof", n.psd.dof, "-", "equivalent chi-square dof of each PSD value");
  out.write_scalar(g + "/peak_frequency_Hz", n.tone.peak_frequency_Hz, "Hz",
                   "largest peak over the floor (f >= 2 cutoff)");
  out.write_scalar(g + "/peak_to_floor_dB", n.tone.peak_to_floor_dB, "dB",
                   "that peak over the local floor");
  out.write_scalar(g + "/chance_dB", n.tone.chance_dB, "dB",
                   "level a Gaussian-noise peak exceeds with probability tone_alpha");
  out.write_scalar(g + "/threshold_dB", n.tone.threshold_dB, "dB", "max(chance_dB, tone_min_dB)");
  out.write_int(g + "/tone", n.tone.tone ? 1 : 0, "1: peak_to_floor_dB > threshold_dB");
}

/// One test's signals and its regression points (block means).
void write_test_series(Output& out, const std::string& g, const lt::Record& rec, const lt::TestResult& r) {
  const std::string s = g + "/series";
  out.write(s + "/time_s", rec.time_s, "s", "time");
  out.write(s + "/revolution", r.revolution, "rev", "rock revolutions since the first contact");
  out.write(s + "/depth_m", r.depth_m, "m",
            "smoothed cutter penetration below the original surface");
  out.write(s + "/groove_depth_m", r.groove_depth_m, "m",
            "depth of the groove left by the earlier revolutions");
  out.write(s + "/doc_m", r.doc_m, "m", "depth of cut");
  out.write(s + "/aoc_m2", r.aoc_m2, "m2", "area of cut");
  out.write(s + "/fn_N", r.fn_N, "N", "smoothed axial (normal) force");
  out.write(s + "/ft_N", r.ft_N, "N", "smoothed tangential force");
  out.write(s + "/fr_N", r.fr_N, "N", "smoothed radial force (0 when not recorded)");
  out.write(s + "/fn_raw_N", rec.fn_N, "N", "raw axial force");
  out.write(s + "/ft_raw_N", rec.ft_N, "N", "raw tangential force");
  out.write(s + "/fr_raw_N", rec.fr_N, "N", "raw radial force (0 when not recorded)");
  const std::string b = g + "/blocks";
  out.write(b + "/revolution", r.blocks.revolution, "rev", "block centre (mean revolution)");
  out.write(b + "/time_s", r.blocks.time_s, "s", "block mean time");
  out.write(b + "/aoc_m2", r.blocks.aoc_m2, "m2", "block mean area of cut (regression x)");
  out.write(b + "/doc_m", r.blocks.doc_m, "m", "block mean depth of cut");
  out.write(b + "/fn_N", r.blocks.fn_N, "N", "block mean smoothed axial force (regression y)");
  out.write(b + "/ft_N", r.blocks.ft_N, "N", "block mean smoothed tangential force (regression y)");
  out.write(b + "/fr_N", r.blocks.fr_N, "N", "block mean smoothed radial force");
  out.write(b + "/samples", Eigen::VectorXd(r.blocks.samples.cast<double>()), "-",
            "samples per block");
}

/// One test's regression: DS, SE, aggressiveness with their errors and intervals.
void write_test_fit(Output& out, const std::string& g, const lt::TestResult& r, const lt::AnalysisOptions& o) {
  const std::string f = g + "/fit";
  out.write_scalar(f + "/drilling_strength_Pa", r.drilling_strength_Pa, "Pa",
                   "DS: slope of Fn on the area of cut");
  out.write_scalar(f + "/drilling_strength_se_Pa", r.drilling_strength_se_Pa, "Pa",
                   "standard error of DS");
  out.write_scalar(f + "/drilling_strength_ci_Pa", r.drilling_strength_ci_Pa, "Pa",
                   "half-width of the DS confidence interval");
  out.write_scalar(f + "/specific_energy_Pa", r.specific_energy_Pa, "Pa",
                   "SE: slope of Ft on the area of cut");
  out.write_scalar(f + "/specific_energy_se_Pa", r.specific_energy_se_Pa, "Pa",
                   "standard error of SE");
  out.write_scalar(f + "/specific_energy_ci_Pa", r.specific_energy_ci_Pa, "Pa",
                   "half-width of the SE confidence interval");
  out.write_scalar(f + "/aggressiveness", r.aggressiveness, "-",
                   "SE / DS (= Ft / Fn for the proportional model)");
  out.write_scalar(f + "/aggressiveness_se", r.aggressiveness_se, "-",
                   "standard error (delta method)");
  out.write_scalar(f + "/aggressiveness_ci", r.aggressiveness_ci, "-",
                   "half-width of the confidence interval");
  out.write_scalar(f + "/cov_ds_se_Pa2", r.cov_ds_se_Pa2, "Pa2", "covariance of DS and SE");
  out.write_scalar(f + "/fn_intercept_N", r.fn_fit.intercept, "N",
                   "Fn at zero area of cut (0: proportional model)");
  out.write_scalar(f + "/ft_intercept_N", r.ft_fit.intercept, "N",
                   "Ft at zero area of cut (0: proportional model)");
  out.write_scalar(f + "/fn_r2", r.fn_fit.r2, "-", "R^2 of the Fn fit");
  out.write_scalar(f + "/ft_r2", r.ft_fit.r2, "-", "R^2 of the Ft fit");
  out.write_int(f + "/dof", r.fn_fit.dof, "residual degrees of freedom of the fits");
  out.write_scalar(f + "/t_factor", r.t_factor, "-", "Student-t factor of the intervals");
  out.write_scalar(f + "/confidence", o.confidence, "-", "confidence level of the intervals");
}

void write_test(Output& out, const std::string& g, const Case& c, const CaseTable& t,
                const lt::Record& rec, const lt::TestResult& r, const lt::AnalysisOptions& o) {
  out.attr(g, "label", label_of(t));
  out.attr(g, "file", record_path(c, t));
  out.attr(g, "rock", t.str("rock"));
  write_test_series(out, g, rec, r);
  write_test_fit(out, g, r, o);
  for (const lt::ChannelNoise& n : r.noise) write_noise(out, g + "/noise/" + n.name, n);
  out.write_scalar(g + "/rpm_nominal", t.real("rpm"), "rev/min", "nominal rock speed (case)");
  out.write_scalar(g + "/rpm_measured", r.rpm_measured, "rev/min",
                   "mean rock speed over the analysed part");
  out.write_scalar(g + "/track_radius_m", t.real("track_radius_m"), "m", "track radius");
  out.write_scalar(g + "/cutting_speed_m_s",
                   2 * M_PI * t.real("track_radius_m") * r.rpm_measured / 60, "m/s",
                   "tangential cutting speed 2 pi R n");
  out.write_scalar(g + "/confining_pressure_Pa", t.real("confining_pressure_Pa"), "Pa",
                   "confining pressure");
  out.write_scalar(g + "/revolutions", r.revolutions, "rev",
                   "revolutions from the first contact to the end");
  out.write_scalar(g + "/sample_rate_Hz", r.sample_rate_Hz, "Hz", "record sampling rate");
  out.write_scalar(g + "/cut_start_s", r.cut_start_s, "s", "time of the first contact");
  out.write_int(g + "/first_analysed", static_cast<long>(r.first_analysed),
                "first sample after the dropped revolutions");
  out.write_scalar(g + "/mean_doc_m", r.mean_doc_m, "m",
                   "mean depth of cut over the analysed part");
  out.write_scalar(g + "/mean_aoc_m2", r.mean_aoc_m2, "m2",
                   "mean area of cut over the analysed part");
  out.write_scalar(g + "/mean_fr_N", r.mean_fr_N, "N",
                   "mean smoothed radial force (NaN when not recorded)");
}

void summarise_test(Output& out, const std::string& k, const std::string& label, double rpm,
                    const lt::TestResult& r) {
  out.summary(k + ".label", label);
  out.summary(k + ".rpm", rpm);
  out.summary(k + ".rpm_measured", r.rpm_measured);
  out.summary(k + ".drilling_strength_Pa", r.drilling_strength_Pa);
  out.summary(k + ".drilling_strength_ci_Pa", r.drilling_strength_ci_Pa);
  out.summary(k + ".specific_energy_Pa", r.specific_energy_Pa);
  out.summary(k + ".specific_energy_ci_Pa", r.specific_energy_ci_Pa);
  out.summary(k + ".aggressiveness", r.aggressiveness);
  out.summary(k + ".aggressiveness_ci", r.aggressiveness_ci);
  out.summary(k + ".mean_doc_m", r.mean_doc_m);
  out.summary_bool(k + ".noise_normal", r.all_normal);
  double pmin = 1.0;
  const lt::ChannelNoise* loud = nullptr;
  for (const lt::ChannelNoise& n : r.noise) {
    pmin = std::min(pmin, n.normality.p_value);
    if (n.tone.tone && (!loud || n.tone.peak_to_floor_dB > loud->tone.peak_to_floor_dB)) loud = &n;
  }
  out.summary(k + ".noise_p_min", pmin);
  out.summary_bool(k + ".tone", r.any_tone);
  out.summary(k + ".tone_channel", loud ? loud->name : std::string("none"));
  out.summary(k + ".tone_frequency_Hz", loud ? loud->tone.peak_frequency_Hz : lt::kNaN);
}

void write_rate(Output& out, const std::string& q, const std::string& unit, const lt::RateFit& f) {
  const std::string g = "/cutter_test/rate/fit/" + q;
  out.write_scalar(g + "/linear_slope", f.linear.slope, unit + " per rev/min", "slope against RPM");
  out.write_scalar(g + "/linear_slope_se", f.linear.slope_se, unit + " per rev/min",
                   "its standard error");
  out.write_scalar(g + "/linear_slope_ci", f.linear_slope_ci, unit + " per rev/min",
                   "its CI half-width (t, n - 2 dof)");
  out.write_scalar(g + "/linear_intercept", f.linear.intercept, unit,
                   "value at 0 rev/min of the linear fit");
  out.write_scalar(g + "/linear_chi2_dof", f.linear.chi2_dof, "-",
                   "weighted fit: chi2 / dof (Birge ratio)");
  out.write_scalar(g + "/log_slope", f.log.slope, unit,
                   "slope against ln(RPM) (per e-fold; x ln 10 per decade)");
  out.write_scalar(g + "/log_slope_se", f.log.slope_se, unit, "its standard error");
  out.write_scalar(g + "/log_slope_ci", f.log_slope_ci, unit, "its CI half-width");
  out.write_scalar(g + "/log_intercept", f.log.intercept, unit,
                   "value at 1 rev/min of the log fit");
  out.write_scalar(g + "/value_ref", f.value_ref, unit, "linear fit at reference_rpm");
  out.write_scalar(g + "/value_ref_se", f.value_ref_se, unit, "its standard error");
  out.write_scalar(g + "/relative_slope", f.relative_slope, "-",
                   "slope * reference_rpm / value_ref");
  out.write_int(g + "/weighted", f.linear.weighted ? 1 : 0, "1: weighted by 1 / se^2 of each test");
  out.write_int(g + "/n", f.linear.n, "tests in the fit");
}

void write_cutter(Output& out, const Setup& s) {
  const lt::CutterGeometry& geo = s.profile->geometry();
  out.write_scalar("/cutter_test/cutter/diameter_m", geo.diameter_m, "m", "cutter diameter");
  out.write_scalar("/cutter_test/cutter/chamfer_m", geo.chamfer_width_m, "m",
                   "chamfer radial width");
  out.write_scalar("/cutter_test/cutter/chamfer_angle_deg", geo.chamfer_angle_rad / kDeg, "deg",
                   "chamfer angle");
  out.write_scalar("/cutter_test/cutter/back_rake_deg", geo.back_rake_rad / kDeg, "deg",
                   "back rake");
  const int m = 201;
  const double rr = s.profile->radius_m();
  Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(m, -rr, rr), h(m);
  for (int i = 0; i < m; ++i) h[i] = s.profile->height(y[i]);
  out.write("/cutter_test/cutter/outline_y_m", y, "m", "lateral offset of the lower outline");
  out.write("/cutter_test/cutter/outline_height_m", h, "m",
            "height of the lower outline above its lowest point");
  Eigen::VectorXd d = Eigen::VectorXd::LinSpaced(m, 0, 0.5 * rr), a(m);
  for (int i = 0; i < m; ++i) a[i] = s.profile->segment_area(d[i]);
  out.write("/cutter_test/cutter/segment_depth_m", d, "m", "penetration into a flat surface");
  out.write("/cutter_test/cutter/segment_area_m2", a, "m2", "area cut from a flat surface S(h)");
}

void write_options(Output& out, const lt::AnalysisOptions& o) {
  out.write_scalar("/cutter_test/options/cutoff_Hz", o.cutoff_Hz, "Hz", "low-pass cutoff");
  out.write_int("/cutter_test/options/filter_order", o.filter_order, "Butterworth order per pass");
  out.write_int("/cutter_test/options/drop_revolutions", o.drop_revolutions, "revolutions dropped");
  out.write_int("/cutter_test/options/blocks_per_revolution", o.blocks_per_revolution,
                "regression points per revolution");
  out.write_string("/cutter_test/options/model", o.through_origin ? "proportional" : "affine",
                   "regression model");
  out.write_scalar("/cutter_test/options/confidence", o.confidence, "-", "confidence level");
}

/// Per test: its speed and the quantities whose rate sensitivity is fitted.
struct RateTable {
  std::vector<double> rpm, rpm_nom, ds, ds_se, ds_ci, se, se_se, se_ci, ag, ag_se, ag_ci, z, z_se;
  std::vector<std::string> labels;
  void add(const std::string& label, double rpm_nominal, const lt::TestResult& r) {
    labels.push_back(label);
    rpm.push_back(r.rpm_measured);
    rpm_nom.push_back(rpm_nominal);
    ds.push_back(r.drilling_strength_Pa);
    ds_se.push_back(r.drilling_strength_se_Pa);
    ds_ci.push_back(r.drilling_strength_ci_Pa);
    se.push_back(r.specific_energy_Pa);
    se_se.push_back(r.specific_energy_se_Pa);
    se_ci.push_back(r.specific_energy_ci_Pa);
    ag.push_back(r.aggressiveness);
    ag_se.push_back(r.aggressiveness_se);
    ag_ci.push_back(r.aggressiveness_ci);
    const lt::Ratio zeta = lt::strength_ratio(r);  // the drill-string law's ds_ratio
    z.push_back(zeta.value);
    z_se.push_back(zeta.se);
  }
};

/// Each test evaluated and written; Ctrl-C stops between tests.
RateTable evaluate_tests(const Case& c, const Setup& s, Output& out, RunContext& ctx) {
  const std::vector<CaseTable>& tests = c.array(kTests);
  RateTable rt;
  ctx.begin("cutter_test", static_cast<double>(tests.size()), "tests");
  for (std::size_t k = 0; k < tests.size(); ++k) {
    const CaseTable& t = tests[k];
    const lt::Record rec = load_test(c, s, t);
    const lt::TestResult r = lt::analyse_test(rec, *s.profile, s.opt);
    char key[32];
    std::snprintf(key, sizeof key, "test_%02zu", k);
    write_test(out, std::string("/cutter_test/") + key, c, t, rec, r, s.opt);
    summarise_test(out, std::string("cutter_test.") + key, label_of(t), t.real("rpm"), r);
    rt.add(label_of(t), t.real("rpm"), r);
    if (!ctx.update(static_cast<double>(k + 1))) break;
  }
  ctx.end();
  return rt;
}

void write_rate_table(Output& out, const RateTable& rt) {
  const std::string g = "/cutter_test/rate";
  out.write_strings(g + "/label", rt.labels, "test labels");
  out.write(g + "/rpm", rt.rpm, "rev/min", "measured mean rock speed of each test");
  out.write(g + "/rpm_nominal", rt.rpm_nom, "rev/min", "nominal rock speed of each test");
  out.write(g + "/drilling_strength_Pa", rt.ds, "Pa", "DS of each test");
  out.write(g + "/drilling_strength_ci_Pa", rt.ds_ci, "Pa", "CI half-width of DS");
  out.write(g + "/specific_energy_Pa", rt.se, "Pa", "SE of each test");
  out.write(g + "/specific_energy_ci_Pa", rt.se_ci, "Pa", "CI half-width of SE");
  out.write(g + "/aggressiveness", rt.ag, "-", "aggressiveness SE / DS of each test");
  out.write(g + "/aggressiveness_ci", rt.ag_ci, "-", "CI half-width of the aggressiveness");
  out.write(g + "/zeta", rt.z, "-", "DS / SE of each test (bit_rock.ds_ratio)");
  out.write(g + "/zeta_se", rt.z_se, "-", "standard error of DS / SE");
  out.write_int(g + "/tests", static_cast<long>(rt.rpm.size()), "tests evaluated");
  out.summary("cutter_test.tests", rt.rpm.size());
}

/// The rate fits of DS, SE, aggressiveness and zeta, and the values for the drill-string
/// bit-rock law (bit_rock table): SE as a weighted mean over the tests, zeta = DS / SE at the
/// reference speed and its relative slope beta.
void write_rate_fits(Output& out, const Setup& s, const RateTable& rt) {
  const auto vec = [](const std::vector<double>& v) {
    return Eigen::VectorXd(
        Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  };
  const double conf = s.opt.confidence, ref = s.reference_rpm;
  const lt::RateFit fds = lt::fit_rate(vec(rt.rpm), vec(rt.ds), vec(rt.ds_se), ref, conf);
  const lt::RateFit fse = lt::fit_rate(vec(rt.rpm), vec(rt.se), vec(rt.se_se), ref, conf);
  const lt::RateFit fag = lt::fit_rate(vec(rt.rpm), vec(rt.ag), vec(rt.ag_se), ref, conf);
  const lt::RateFit fz = lt::fit_rate(vec(rt.rpm), vec(rt.z), vec(rt.z_se), ref, conf);
  write_rate(out, "drilling_strength", "Pa", fds);
  write_rate(out, "specific_energy", "Pa", fse);
  write_rate(out, "aggressiveness", "-", fag);
  write_rate(out, "zeta", "-", fz);
  const std::string k = "cutter_test.rate.";
  out.summary(k + "drilling_strength_Pa_per_rpm", fds.linear.slope);
  out.summary(k + "drilling_strength_Pa_per_rpm_ci", fds.linear_slope_ci);
  out.summary(k + "drilling_strength_Pa_per_ln_rpm", fds.log.slope);
  out.summary(k + "drilling_strength_Pa_per_ln_rpm_ci", fds.log_slope_ci);
  out.summary(k + "specific_energy_Pa_per_rpm", fse.linear.slope);
  out.summary(k + "specific_energy_Pa_per_rpm_ci", fse.linear_slope_ci);
  out.summary(k + "specific_energy_Pa_per_ln_rpm", fse.log.slope);
  out.summary(k + "specific_energy_Pa_per_ln_rpm_ci", fse.log_slope_ci);
  out.summary(k + "aggressiveness_per_rpm", fag.linear.slope);
  out.summary(k + "aggressiveness_per_rpm_ci", fag.linear_slope_ci);
  out.summary(k + "aggressiveness_per_ln_rpm", fag.log.slope);
  out.summary(k + "aggressiveness_per_ln_rpm_ci", fag.log_slope_ci);
  const std::string cal = "cutter_test.calibration.";
  out.summary(cal + "reference_rpm", ref);
  out.summary(cal + "specific_energy_Pa", lt::weighted_mean(rt.se, rt.se_se));
  out.summary(cal + "ds_ratio", fz.value_ref);
  out.summary(cal + "ds_ratio_se", fz.value_ref_se);
  out.summary(cal + "rate_sensitivity", fz.relative_slope);
}

void run(const Case& c, Output& out, RunContext& ctx) {
  const Setup s = setup(c);
  write_cutter(out, s);
  write_options(out, s.opt);
  const RateTable rt = evaluate_tests(c, s, out, ctx);
  write_rate_table(out, rt);
  if (rt.rpm.size() < 2) {
    out.summary("cutter_test.rate.note", "rate sensitivity needs at least 2 tests");
    return;
  }
  write_rate_fits(out, s, rt);
}

}  // namespace

void register_cutter_test() {
  register_tables(registry());
  add_scene({"cutter_test", validate, run});
}

}  // namespace drillsim::app
