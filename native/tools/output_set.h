// The CLI's one output policy (docs/TIMELINE.md "Outputs"): every command declares the files it will
// write before it starts working, and writes them as a set at the end.
//
//   OutputSet outputs({timeline_path});                 // the files the command reads
//   outputs.add(out, {".npz", ".bvh", ".json"}, "--out");   // refused now, before any work, when …
//   Motion m = generate(...);                            // … (long work)
//   outputs.write_all([&](const std::string& target, const std::string& temporary) { write_npz(temporary, …); });
//
// add() refuses, with an ft::Error naming the path: an output that is one of the inputs (the same file,
// however it is spelled: links, "./", relative paths), an extension other than those the command writes,
// the same output twice, an output that is a folder, and a folder that does not exist or cannot be
// written. write_all() writes each output to a unique temporary beside its target, then renames them all
// into place: a failure while writing leaves no new file and no temporary behind, and so does Ctrl-C,
// which only sets a flag while the set is written (tools/interrupt.h) and then ends the command with exit
// code 130; a second Ctrl-C aborts at once.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace ft::cli {

class OutputSet {
 public:
  explicit OutputSet(std::vector<std::string> inputs);
  ~OutputSet();  // removes any temporary still on disk
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  void add(const std::string& path, const std::vector<std::string>& extensions, const std::string& option);
  const std::vector<std::string>& paths() const { return targets_; }
  bool empty() const { return targets_.empty(); }

  using Writer = std::function<void(const std::string& target, const std::string& temporary)>;
  void write_all(const Writer& writer);

 private:
  void remove_temporaries();

  std::vector<std::string> inputs_, targets_, temporaries_;
};

// The extension of a path in lower case, with its dot (".npz"; "" when there is none).
std::string lower_extension(const std::string& path);

}  // namespace ft::cli
