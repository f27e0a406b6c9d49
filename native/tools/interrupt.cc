#include "interrupt.h"

#include <unistd.h>

#include <csignal>
#include <cstring>

namespace ft::cli {
namespace {

std::atomic<bool> interrupted{false};
const char* next_step = "";

// Async-signal-safe only: set the flag, say so with write(2), and let a second Ctrl-C end the process.
extern "C" void on_interrupt(int) {
  interrupted.store(true);
  static const char head[] = "\nfreetalker: interrupted, ", tail[] = " (Ctrl-C again to abort)\n";
  [[maybe_unused]] ssize_t ignored = write(STDERR_FILENO, head, sizeof head - 1);
  ignored = write(STDERR_FILENO, next_step, std::strlen(next_step));
  ignored = write(STDERR_FILENO, tail, sizeof tail - 1);
  std::signal(SIGINT, SIG_DFL);
}

}  // namespace

InterruptScope::InterruptScope(const char* what_happens_next) {
  next_step = what_happens_next;
  interrupted.store(false);
  previous_ = std::signal(SIGINT, on_interrupt);
}

InterruptScope::~InterruptScope() { std::signal(SIGINT, previous_); }

const std::atomic<bool>* InterruptScope::flag() const { return &interrupted; }

}  // namespace ft::cli
