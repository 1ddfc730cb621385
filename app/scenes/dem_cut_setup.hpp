#pragma once
// The [cut] table as engine parameters, shared by dem_cut (one cut), dem_cut_series (a set of
// cuts for the paper's figures) and the force_map point runner.
#include "dem_case.hpp"
#include "drillsim/app/case.hpp"
#include "drillsim/app/output.hpp"
#include "drillsim/dem/cutting.hpp"

#include <Eigen/Dense>

#include <memory>
#include <string>
#include <vector>

namespace drillsim::app {

/// The validated [rock], [specimen], [dem] and [cut] tables as engine parameters.
struct CutSetup {
  DemSetup dem;
  dem::CuttingParams params;
  std::string variant;
};

/// Read and validate [cut] (with the DEM tables); throws InputError naming the field.
CutSetup dem_cut_setup(const Case& c);
/// DEM steps of the cut (settling and travel) at the smallest time step the case allows: an
/// upper estimate for the output checks.
double cut_steps_estimate(const CutSetup& cs);
/// The cutter geometry of a variant ("sharp", "chamfered", "dull") with the [cut] dimensions.
dem::CutterGeometry dem_cut_geometry(const Case& c, const std::string& variant);
/// The rate model a cut runs with: the one decision dem_cut, dem_cut_series and the force_map
/// point runner share. requested: "none", "C" or "D" ("" = [rock].rate_model); the slopes and
/// the reference speed are [rock]'s whatever [rock].rate_model says; D runs the elastoplastic
/// contact (seed 3.4.2, whose yield overlap it varies). A C or D whose slope is zero would run
/// rate-independent under the name C or D: refused (InputError naming `who` and the slope).
struct CutRateChoice {
  std::string name;              ///< dem::rate_model_name(model.kind): none, C, D
  dem::CuttingRateModel model;   ///< evaluated at the cutting speed every step
  bool elastoplastic = false;    ///< the cut turns the elastoplastic contact on (D)
  std::string describe() const;  ///< e.g. "C: sigma_c [1 + 1 s/m (v - 0.6283 m/s)]"
};
CutRateChoice dem_cut_rate_choice(const Case& c, const DemSetup& s, const std::string& requested,
                                  const std::string& who);
/// Build the cut; an engine ParameterError becomes an InputError naming the [cut] field.
std::unique_ptr<dem::CuttingRun> dem_cut_make_run(const Case& c, const dem::Specimen& rock, const dem::CuttingParams& p);
/// Stationarity, cuttings and domain bookkeeping of a cut into G/{stationarity,cuttings,domain}.
void dem_cut_write_steady_domain(Output& out, const std::string& G, const dem::CuttingSummary& sum,
                                 const std::vector<dem::RemovalEvent>& events);
/// The same headline numbers into summary.json under S (e.g. "dem_cut.").
void dem_cut_summary_steady_domain(Output& out, const std::string& S, const dem::CuttingSummary& sum,
                                   const dem::CuttingParams& p);
/// The cutter-frame field grids of a cut (seed Fig. 8, 13) into group fg.
void dem_cut_write_fields(Output& out, const std::string& fg, const dem::FieldGridParams& g,
                          const dem::CutterFrameFields& F, const dem::CutterProfile& profile);

}  // namespace drillsim::app
