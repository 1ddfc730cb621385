#pragma once
// The end-of-run report (docs/OUTPUTS.md "End-of-run report"): the status line, each scene's
// headline numbers with units, every warning, and where the files are. Built from what the
// scenes put in summary.json, so a scene reports by writing its summary and warnings.
#include "drillsim/app/output.hpp"

#include <string>
#include <vector>

namespace drillsim::app {

/// Headline lines of one scene from its summary.json object, as JSON text (empty for a scene
/// that wrote nothing, e.g. an interrupted one, or text that is not a JSON object). Numbers
/// carry their units.
std::vector<std::string> scene_headlines(const std::string& scene, const std::string& summary_object_json);

struct RunReport {
  std::string status_line;  ///< "drillsim: complete: …" (the first line, status first)
  std::vector<std::string> scenes;
  std::string summary_json;  ///< Output::summary_text()
  std::vector<Output::Note> warnings;
  std::vector<std::string> files;  ///< paths written
  std::string plot_hint;           ///< how to draw the figures ("" for none)
};

/// The report as printed: status line, "  scene: headline" lines, "warnings (n):" with one
/// line each, "files:" and the plot hint.
std::string format_report(const RunReport& r);

}  // namespace drillsim::app
