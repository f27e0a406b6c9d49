// freetalker card MODEL.ftm [--merge CARD.json] [--out OUT.ftm]
// Prints a model file's card (data, licence, steps, metrics: DESIGN §7) as JSON, or merges the keys of
// CARD.json into it (top-level keys replace, null removes) and saves the model atomically.
#ifdef FT_HAVE_ENGINE

#include <cstdio>
#include <fstream>
#include <memory>

#include "commands.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/model_file.h"

namespace ft::cli {

void add_card_command(CLI::App& app) {
  struct Options {
    std::string model, merge, out;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand("card", "Print a model's card, or merge a JSON object into it");
  sub->add_option("model", opt->model, "model file (.ftm)")->required()->check(CLI::ExistingFile);
  sub->add_option("--merge", opt->merge, "JSON object whose top-level keys replace the card's (null removes a key)")
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--out", opt->out, "write the result here instead of over MODEL");
  sub->callback([opt] {
    ModelBundle model = load_model(opt->model);
    if (opt->merge.empty()) {
      std::printf("%s\n", model.card.dump(2).c_str());
      return;
    }
    std::ifstream in(opt->merge);
    nlohmann::json patch;
    try {
      in >> patch;
    } catch (const std::exception& e) {
      throw Error(opt->merge + ": not valid JSON (" + e.what() + ")");
    }
    if (!patch.is_object()) throw Error(opt->merge + ": must hold a JSON object");
    if (!model.card.is_object()) model.card = nlohmann::json::object();
    for (const auto& item : patch.items()) {
      if (item.value().is_null()) model.card.erase(item.key());
      else model.card[item.key()] = item.value();
    }
    const std::string out = opt->out.empty() ? opt->model : opt->out;
    save_model(out, model);
    std::printf("card of %s: %zu keys, saved to %s\n", opt->model.c_str(), model.card.size(), out.c_str());
  });
}

}  // namespace ft::cli
#endif
