#include "output_set.h"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <system_error>

#include "freetalker/base/error.h"
#include "interrupt.h"

namespace ft::cli {
namespace {

namespace fs = std::filesystem;

// The same file, whether or not it exists yet: equivalent() for existing paths (links, hard links),
// else the lexically normalised absolute paths.
bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(fs::absolute(a), ec) == fs::weakly_canonical(fs::absolute(b), ec);
}

std::string folder_of(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

std::string joined(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

// A name no other run or command picks: hidden, beside the target (so the rename stays on one file
// system), with the target's extension (writers that look at it see the real one).
std::string unique_temporary(const std::string& target) {
  static std::atomic<int> counter{0};
  const fs::path p(target);
  const std::string name = "." + p.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++) + p.extension().string();
  return (p.parent_path() / name).string();
}

}  // namespace

std::string lower_extension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

OutputSet::OutputSet(std::vector<std::string> inputs) {
  for (std::string& input : inputs)
    if (!input.empty()) inputs_.push_back(std::move(input));  // an option left unset names no file
}

OutputSet::~OutputSet() { remove_temporaries(); }

void OutputSet::add(const std::string& path, const std::vector<std::string>& extensions, const std::string& option) {
  const std::string where = option + " " + path;
  if (std::find(extensions.begin(), extensions.end(), lower_extension(path)) == extensions.end())
    throw Error(where + ": the output must end in " + joined(extensions) + " (that is what this command writes)");
  for (const std::string& input : inputs_)
    if (same_file(path, input)) throw Error(where + ": this is the input file " + input + "; refusing to overwrite it");
  for (const std::string& other : targets_)
    if (same_file(path, other)) throw Error(where + ": the same output is named twice");
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error(where + ": is a folder, not a file");
  const std::string folder = folder_of(path);
  if (!fs::is_directory(folder, ec)) throw Error(where + ": the folder " + folder + " does not exist");
  if (::access(folder.c_str(), W_OK) != 0)
    throw Error(where + ": the folder " + folder + " is not writable (" + std::error_code(errno, std::generic_category()).message() + ")");
  targets_.push_back(path);
}

void OutputSet::remove_temporaries() {
  std::error_code ec;
  for (const std::string& t : temporaries_) fs::remove(t, ec);
  temporaries_.clear();
}

void OutputSet::write_all(const Writer& writer) {
  bool interrupted = false;
  {
    // A Ctrl-C now only sets a flag: the set is finished or cleaned up first (a second one aborts).
    const InterruptScope ctrl_c("nothing will be written");
    try {
      for (const std::string& target : targets_) {
        if (ctrl_c.flag()->load()) break;
        temporaries_.push_back(unique_temporary(target));
        writer(target, temporaries_.back());
      }
      interrupted = ctrl_c.flag()->load();
      for (std::size_t i = 0; !interrupted && i < targets_.size(); ++i) {
        std::error_code ec;
        fs::rename(temporaries_[i], targets_[i], ec);
        if (ec) throw Error(targets_[i] + ": cannot put the output in place (" + ec.message() + ")");
      }
      if (!interrupted) temporaries_.clear();
    } catch (...) {
      remove_temporaries();
      throw;
    }
    remove_temporaries();
  }
  if (interrupted) {
    std::fprintf(stderr, "freetalker: interrupted while writing; nothing written\n");
    throw CLI::RuntimeError(130);
  }
}

}  // namespace ft::cli
