#include <cstdio>
#include <exception>

#include "commands.h"
#include "freetalker/base/error.h"

int main(int argc, char** argv) {
  CLI::App app{"FreeTalker: speech- and text-driven whole-body motion for SMPL-X speakers"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "freetalker 0.1.0");
  ft::cli::add_features_command(app);
  ft::cli::add_audio_command(app);
  ft::cli::add_info_command(app);
  ft::cli::add_convert_command(app);
  ft::cli::add_synth_command(app);
  ft::cli::add_pair_speech_command(app);
#ifdef FT_HAVE_ENGINE
  ft::cli::add_train_command(app);
  ft::cli::add_bench_command(app);
  ft::cli::add_text_command(app);
  ft::cli::add_generate_command(app);
  ft::cli::add_eval_command(app);
  ft::cli::add_card_command(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // Usage errors (a bad option or value) exit 2, as most tools do; --help and --version exit 0, and
    // a callback's CLI::RuntimeError keeps its code (130 after Ctrl-C).
    const int code = app.exit(e);
    return code == 0 || dynamic_cast<const CLI::RuntimeError*>(&e) != nullptr ? code : 2;
  } catch (const ft::Error& e) {
    std::fprintf(stderr, "freetalker: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "freetalker: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
