// Ctrl-C for the long commands (train, generate, eval): the first Ctrl-C sets a flag that the native
// call checks between steps and says what happens next; a second one gets the default action (the
// process ends at once). The caller's handler comes back when the scope ends, however it ends.
//
//   InterruptScope ctrl_c("stopping after this step");
//   generate(timeline, config, progress, ctrl_c.flag());   // throws ft::Cancelled after a Ctrl-C
#pragma once

#include <atomic>

namespace ft::cli {

class InterruptScope {
 public:
  explicit InterruptScope(const char* what_happens_next);   // a string literal (kept, not copied)
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
  const std::atomic<bool>* flag() const;

 private:
  void (*previous_)(int);
};

}  // namespace ft::cli
