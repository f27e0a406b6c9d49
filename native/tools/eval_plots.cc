// Evaluation plots with PLplot (pngcairo): metrics bars, the γ sweep, per-action phrasing accuracy.
#include "eval_plots.h"

#include <plplot/plstream.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>

#include "freetalker/base/error.h"

namespace ft::cli {
namespace {

using nlohmann::json;

// cmap0 slots: 0 background, 1 ink, 2.. one per series (ground truth first).
const int kPalette[][3] = {{255, 255, 255}, {30, 30, 30},   {150, 150, 150}, {31, 119, 180},
                           {255, 127, 14},  {44, 160, 44},  {214, 39, 40},   {148, 103, 189}};
constexpr int kSeriesColours = 6;

std::unique_ptr<plstream> open_png(const std::string& path, int width, int height, int columns = 1, int rows = 1) {
  auto pls = std::make_unique<plstream>();
  pls->sdev("pngcairo");
  pls->sfnam(path.c_str());
  pls->spage(0, 0, width, height, 0, 0);
  for (int i = 0; i < 8; ++i) pls->scol0(i, kPalette[i][0], kPalette[i][1], kPalette[i][2]);
  pls->ssub(columns, rows);
  pls->init();
  return pls;
}

double number(const json& j, const std::string& pointer) {
  const json::json_pointer p(pointer);
  return j.contains(p) && j[p].is_number() ? j[p].get<double>() : std::nan("");
}

void bar(plstream& pls, double x, double width, double height, int colour) {
  PLFLT xs[4] = {x - width / 2, x - width / 2, x + width / 2, x + width / 2};
  PLFLT ys[4] = {0, height, height, 0};
  pls.col0(colour);
  pls.fill(4, xs, ys);
  pls.col0(1);
  pls.line(4, xs, ys);
}

struct Panel {
  const char* title;
  const char* pointer;     // in a subject's entry
  const char* reference;   // in "ground_truth" ("" = no bar; "=1" a constant 1)
};

// metrics.png, 4 × 2 panels.
constexpr Panel kMetricPanels[] = {{"acceleration / ground truth", "/held_out/acceleration/ratio", "=1"},
                                   {"jerk / ground truth", "/held_out/jerk/ratio", "=1"},
                                   {"FD kinetic (lower is better)", "/held_out/frechet_kinetic", ""},
                                   {"foot skating fraction", "/held_out/foot_skating", "/foot_skating"},
                                   {"SSIM, text clips", "/held_out/ssim/mean", "=1"},
                                   {"beat consistency", "/held_out/beat_consistency/mean", "/beat_consistency/ground_truth"},
                                   {"exact action, held-out phrasings", "/phrasings/accuracy", "/action_accuracy/accuracy"},
                                   {"seams (hatched: naive join)", "/seams/mean", ""}};

bool any_subject_has(const json& subjects, const std::vector<std::string>& names, const char* key) {
  bool any = false;
  for (const auto& n : names) any |= subjects[n].contains(key);
  return any;
}

// One panel of metrics.png: a bar per series (the ground truth first where the panel has a reference)
// with its value above and its name below. The seams panel puts each subject's naive join, hatched,
// beside its DoubleTake bar.
void draw_metric_panel(plstream& pls, const Panel& panel, const json& subjects, const json& gt, const std::vector<std::string>& names) {
  pls.adv(0);
  std::vector<std::pair<std::string, double>> values;
  const std::string ref = panel.reference;
  if (ref == "=1") values.emplace_back("GT", 1.0);
  else if (!ref.empty()) values.emplace_back("GT", number(gt, ref));
  for (const auto& n : names) values.emplace_back(n, number(subjects[n], panel.pointer));
  double top = 0;
  for (const auto& v : values)
    if (std::isfinite(v.second)) top = std::max(top, v.second);
  const bool seams = std::string(panel.pointer) == "/seams/mean";
  if (seams)
    for (const auto& n : names) top = std::max(top, std::isfinite(number(subjects[n], "/seams/naive_mean")) ? number(subjects[n], "/seams/naive_mean") : 0.0);
  if (!(top > 0)) top = 1;
  // Room for four-digit ticks (an FD of 1454) and plain decimals for small ones (foot skating's 0.018):
  // PLplot's default switches those to a ×10ⁿ label drawn over the neighbouring panel.
  pls.vpor(0.17, 0.95, 0.22, 0.88);
  pls.wind(0, double(values.size()), 0, top * 1.15);
  pls.col0(1);
  pls.syax(6, 0);
  pls.box("bc", 0, 0, "bcnstv", 0, 0);
  pls.lab("", "", panel.title);
  for (size_t i = 0; i < values.size(); ++i) {
    const double x = double(i) + 0.5;
    const int colour = 2 + (values[i].first == "GT" ? 0 : int(1 + (i - (ref.empty() ? 0 : 1)) % (kSeriesColours - 1)));
    if (std::isfinite(values[i].second)) {
      if (seams) {
        const double naive = number(subjects[values[i].first], "/seams/naive_mean");
        if (std::isfinite(naive)) {
          pls.psty(3);
          bar(pls, x + 0.18, 0.3, naive, colour);
          pls.psty(0);
        }
        bar(pls, x - 0.18, 0.3, values[i].second, colour);
      } else {
        bar(pls, x, 0.6, values[i].second, colour);
      }
      char text[32];
      std::snprintf(text, sizeof text, top >= 10 ? "%.1f" : "%.3g", values[i].second);
      pls.col0(1);
      pls.ptex(x, values[i].second + top * 0.03, 1, 0, 0.5, text);
    }
    pls.mtex("b", 1.2 + 1.2 * double(i % 2), (x) / double(values.size()), 0.5, values[i].first.c_str());
  }
}

std::string write_metrics_plot(const json& subjects, const json& gt, const std::vector<std::string>& names, const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "metrics.png").string();
  auto pls = open_png(path, 1600, 800, 4, 2);
  pls->schr(0, 0.9);
  for (const Panel& panel : kMetricPanels) draw_metric_panel(*pls, panel, subjects, gt, names);
  pls.reset();   // closing the stream writes the file
  return path;
}

// The γ sweep: per subject, the prompted action's probability (solid) and speech's (dashed) against γ.
std::string write_gamma_sweep_plot(const json& subjects, const std::vector<std::string>& names, const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "gamma_sweep.png").string();
  auto pls = open_png(path, 1100, 700);
  pls->adv(0);
  double gamma_max = 1.0;
  for (const auto& n : names)
    if (subjects[n].contains("gamma_sweep"))
      for (const auto& c : subjects[n]["gamma_sweep"]["curve"]) gamma_max = std::max(gamma_max, c["gamma"].get<double>());
  pls->vpor(0.1, 0.7, 0.18, 0.9);
  pls->wind(0, gamma_max, 0, 1);
  pls->col0(1);
  pls->box("bcnst", gamma_max > 1 ? 0.5 : 0.2, 0, "bcnstv", 0.2, 0);
  pls->lab("γ (text guidance on a speech segment; > 1 extrapolates)", "classifier probability",
           "γ sweep: prompted action (solid) vs co-speech gesture (dashed)");
  int row = 0;
  for (size_t s = 0; s < names.size(); ++s) {
    const json curve = subjects[names[s]].contains("gamma_sweep") ? subjects[names[s]]["gamma_sweep"]["curve"] : json::array();
    if (curve.empty()) continue;
    std::vector<PLFLT> g, a, sp;
    for (const auto& c : curve) g.push_back(c["gamma"]), a.push_back(c["p_action"]), sp.push_back(c["p_speech"]);
    const int colour = 3 + int(s % (kSeriesColours - 1));
    pls->col0(colour);
    pls->width(2.5);
    pls->lsty(1);
    pls->line(int(g.size()), g.data(), a.data());
    pls->poin(int(g.size()), g.data(), a.data(), 17);
    pls->lsty(2);
    pls->line(int(g.size()), g.data(), sp.data());
    pls->lsty(1);
    pls->width(1);
    pls->mtex("rv", 1.5, 0.95 - 0.07 * row++, 0.0, ("— " + names[s]).c_str());   // legend, in the series' colour
    pls->col0(1);
  }
  if (!names.empty() && subjects[names.front()].contains("gamma_sweep")) {
    std::string actions;
    for (const auto& a : subjects[names.front()]["gamma_sweep"]["actions"]) actions += (actions.empty() ? "" : ", ") + a.get<std::string>();
    pls->mtex("b", 5.0, 0.0, 0.0, ("prompts: " + actions).c_str());
  }
  pls.reset();
  return path;
}

// Held-out phrasings: per action (every action any subject was prompted with), a bar per subject of the
// fraction of its prompts classified as that action.
std::string write_phrasings_plot(const json& subjects, const std::vector<std::string>& names, const std::string& dir) {
  std::vector<std::string> actions;
  for (const auto& n : names)
    if (subjects[n].contains("phrasings"))
      for (const auto& a : subjects[n]["phrasings"]["per_action"].items())
        if (std::find(actions.begin(), actions.end(), a.key()) == actions.end()) actions.push_back(a.key());
  const std::string path = (std::filesystem::path(dir) / "phrasings.png").string();
  auto pls = open_png(path, 1600, 650);
  pls->adv(0);
  pls->schr(0, 0.85);
  pls->vpor(0.07, 0.84, 0.4, 0.9);
  pls->wind(0, double(actions.size()), 0, 1.05);
  pls->col0(1);
  pls->box("bc", 0, 0, "bcnstv", 0.25, 0);
  pls->lab("", "fraction classified as the prompted action", "held-out phrasings: text-action accuracy per action");
  const double group = 0.8, w = group / double(std::max<size_t>(1, names.size()));
  for (size_t a = 0; a < actions.size(); ++a) {
    for (size_t s = 0; s < names.size(); ++s) {
      const json::json_pointer p("/phrasings/per_action/" + actions[a]);
      if (!subjects[names[s]].contains(p)) continue;
      const json& e = subjects[names[s]][p];
      const double acc = double(e["correct"].get<int>()) / std::max(1, e["prompts"].get<int>());
      const double x = double(a) + 0.1 + w * (double(s) + 0.5);
      bar(*pls, x, w * 0.9, std::max(acc, 0.005), 3 + int(s % (kSeriesColours - 1)));
    }
    pls->col0(1);
    pls->mtex("bv", 0.8, (double(a) + 0.5) / double(actions.size()), 1.0, actions[a].c_str());   // perpendicular to the axis
  }
  for (size_t s = 0; s < names.size(); ++s) {   // legend, in the series' colours
    pls->col0(3 + int(s % (kSeriesColours - 1)));
    pls->mtex("rv", 1.0, 0.95 - 0.08 * double(s), 0.0, ("■ " + names[s]).c_str());
  }
  pls->col0(1);
  pls.reset();
  return path;
}

}  // namespace

std::vector<std::string> write_eval_plots(const json& report, const std::string& dir) {
  if (!report.contains("subjects") || !report["subjects"].is_object()) throw Error("eval plots: the report has no subjects");
  std::filesystem::create_directories(dir);
  std::vector<std::string> names;
  for (const auto& s : report["subjects"].items()) names.push_back(s.key());
  const json& subjects = report["subjects"];
  std::vector<std::string> written;
  written.push_back(write_metrics_plot(subjects, report["ground_truth"], names, dir));
  if (any_subject_has(subjects, names, "gamma_sweep")) written.push_back(write_gamma_sweep_plot(subjects, names, dir));
  if (any_subject_has(subjects, names, "phrasings")) written.push_back(write_phrasings_plot(subjects, names, dir));
  return written;
}

}  // namespace ft::cli
