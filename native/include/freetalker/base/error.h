// ft::Error — the one exception type the core throws for bad input.
//
//   try { auto clip = ft::read_smplx_npz("talk.npz"); }
//   catch (const ft::Error& e) { std::cerr << e.what(); }  // "talk.npz: key 'poses' missing"
//
// Messages always name the file, field or segment at fault so the add-on, CLI and Python can show
// them as they are. The Python bindings translate ft::Error into ValueError.
#pragma once

#include <stdexcept>
#include <string>

namespace ft {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Thrown when a long operation sees its cancel flag; nothing it was building is kept.
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled") {}
};

}  // namespace ft
