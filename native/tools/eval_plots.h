// PNG plots of an evaluation report (the JSON of ft::evaluate), drawn with PLplot's pngcairo device.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ft::cli {

// Writes dir/metrics.png (one bar chart per metric: ground truth and every subject), dir/gamma_sweep.png
// (the classifier's p(prompted action) and p(speech) against γ, per subject) and dir/phrasings.png
// (held-out phrasing accuracy per action and subject). Returns the paths written; throws ft::Error.
std::vector<std::string> write_eval_plots(const nlohmann::json& report, const std::string& dir);

}  // namespace ft::cli
