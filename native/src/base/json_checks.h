// Internal to the core: checks shared by the JSON formats (dataset.json, timelines).
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "freetalker/base/error.h"

namespace ft::json_checks {

inline std::string joined(const std::vector<std::string>& items) {
  std::string text;
  for (const auto& item : items) text += (text.empty() ? "" : ", ") + item;
  return text;
}

// Unknown keys are an error so a typo never passes silently; the message lists the known ones.
inline void reject_unknown_keys(const nlohmann::json& object, const std::vector<std::string>& known,
                                const std::string& where) {
  std::vector<std::string> unknown;
  for (const auto& item : object.items())
    if (std::find(known.begin(), known.end(), item.key()) == known.end()) unknown.push_back("'" + item.key() + "'");
  if (!unknown.empty())
    throw Error(where + ": unknown key" + std::string(unknown.size() > 1 ? "s " : " ") + joined(unknown) +
                " (known: " + joined(known) + ")");
}

}  // namespace ft::json_checks
