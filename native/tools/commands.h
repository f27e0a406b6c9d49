// The `freetalker` CLI: each subcommand registers its options and a callback on the CLI11 app.
// Callbacks throw ft::Error for bad input; main() prints it and exits with code 1.
#pragma once

#include <CLI/CLI.hpp>

namespace ft::cli {

void add_features_command(CLI::App& app);
void add_audio_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_convert_command(CLI::App& app);  // torch-free: dataset converters
void add_synth_command(CLI::App& app);    // torch-free: the procedural choreographer corpus
void add_pair_speech_command(CLI::App& app);   // torch-free: synthetic speech on real gesture clips
void add_train_command(CLI::App& app);  // needs the torch engine (FT_HAVE_ENGINE)
void add_bench_command(CLI::App& app);  // needs the torch engine (FT_HAVE_ENGINE)
void add_text_command(CLI::App& app);   // needs the torch engine (FT_HAVE_ENGINE)
void add_generate_command(CLI::App& app);  // needs the torch engine (FT_HAVE_ENGINE)
void add_eval_command(CLI::App& app);      // needs the torch engine (FT_HAVE_ENGINE)
void add_card_command(CLI::App& app);      // needs the torch engine (FT_HAVE_ENGINE)
void add_bench_generate_command(CLI::App& bench);  // `bench generate`, registered by add_bench_command
void add_bench_seams_command(CLI::App& bench);     // `bench seams`, likewise

}  // namespace ft::cli
