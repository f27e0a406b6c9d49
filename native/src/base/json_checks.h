// Internal to the core: checks shared by the JSON formats (dataset.json, timelines).
#pragma once

#include <algorithm>
#include <set>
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

// json::parse, but a key given twice in one object is an error (nlohmann keeps the last one silently,
// so a timeline with two "gamma"s would run with whichever came last). Syntax errors name `where`.
inline nlohmann::json parse_without_duplicate_keys(std::istream& in, const std::string& where) {
  using nlohmann::json;
  std::vector<std::set<std::string>> open_objects;
  std::string duplicate;
  const json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) open_objects.emplace_back();
    if (event == json::parse_event_t::object_end && !open_objects.empty()) open_objects.pop_back();
    if (event == json::parse_event_t::key && !open_objects.empty() && !open_objects.back().insert(parsed.get<std::string>()).second &&
        duplicate.empty())
      duplicate = parsed.get<std::string>();
    return true;
  };
  json j;
  try {
    j = json::parse(in, callback);
  } catch (const json::exception& e) {
    throw Error(where + ": not valid JSON (" + e.what() + ")");
  }
  if (!duplicate.empty()) throw Error(where + ": the key '" + duplicate + "' is given twice in one object (remove one)");
  return j;
}

}  // namespace ft::json_checks
