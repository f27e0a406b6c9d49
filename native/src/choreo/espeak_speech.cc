// Synthetic speech for the choreographer corpus: espeak-ng as a subprocess (argv, no shell, so any
// sentence is safe), its streamed WAV decoded by decode_audio_bytes; sentences from a transcript file;
// the gesture cue (onsets + loudness) from the audio features.
#include "freetalker/choreo/espeak_speech.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <sstream>

#include "freetalker/base/error.h"
#include "freetalker/base/file_checks.h"
#include "freetalker/choreo/synthetic_dataset.h"
#include "freetalker/conditions/audio_features.h"

extern char** environ;

namespace ft {
namespace {

// Runs argv[0] (found on PATH) and returns its stdout; stderr is discarded.
std::string run_capture(const std::vector<std::string>& args, int* status) {
  int out[2];
  if (pipe(out) != 0) throw Error("espeak-ng: cannot create a pipe (" + os_error_text(errno) + ")");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, out[0]);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  std::string bytes;
  if (spawned == 0) {
    char buffer[1 << 15];
    ssize_t n;
    while ((n = read(out[0], buffer, sizeof buffer)) > 0) bytes.append(buffer, static_cast<size_t>(n));
  }
  close(out[0]);
  if (spawned != 0) throw Error(args[0] + ": cannot run (" + std::strerror(spawned) + "); install espeak-ng (setup.sh does)");
  waitpid(pid, status, 0);
  return bytes;
}

void put_u32(std::string& s, size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + i] = static_cast<char>((v >> (8 * i)) & 0xff);
}

// espeak-ng streams its WAV with placeholder sizes (0x7fffffff); write the real ones so every reader agrees.
void fix_wav_sizes(std::string& wav) {
  if (wav.size() < 44 || wav.compare(0, 4, "RIFF") != 0) return;
  put_u32(wav, 4, static_cast<std::uint32_t>(wav.size() - 8));
  for (size_t at = 12; at + 8 <= wav.size();) {
    std::uint32_t size = 0;
    for (int i = 0; i < 4; ++i) size |= static_cast<std::uint32_t>(static_cast<unsigned char>(wav[at + 4 + i])) << (8 * i);
    if (wav.compare(at, 4, "data") == 0) {
      put_u32(wav, at + 4, static_cast<std::uint32_t>(wav.size() - at - 8));
      return;
    }
    at += 8 + size + (size & 1);
  }
}

const char* const kBuiltinSentences[] = {
    "Thank you all for coming tonight.",
    "Let me tell you a short story about how this project started.",
    "The first thing I noticed was how quiet the room became.",
    "We tried again and again, and finally it worked.",
    "Now, I know what some of you are thinking.",
    "This is the most important part, so please listen carefully.",
    "On the left you can see the old design, and on the right the new one.",
    "It was not easy, but it was absolutely worth it.",
    "So what does that mean for all of us?",
    "I would like to thank my friends and my family for their support.",
    "Every morning I walk to work and think about the day ahead.",
    "There are three reasons why this matters.",
    "In my spare time I like to cook, read and go hiking in the mountains.",
    "Imagine a city where everyone can get home safely in ten minutes.",
    "That is all from me today, thank you very much.",
};

}  // namespace

bool espeak_available() {
  try {
    int status = 0;
    run_capture({"espeak-ng", "--version"}, &status);
    return WIFEXITED(status) && WEXITSTATUS(status) == 0;
  } catch (const Error&) {
    return false;
  }
}

DecodedAudio speak(const std::string& text, const SpeechVoice& voice) {
  if (text.empty()) throw Error("espeak-ng: empty text");
  int status = 0;
  std::string wav = run_capture({"espeak-ng", "--stdout", "-v", voice.voice, "-s", std::to_string(voice.rate), "-p",
                                 std::to_string(voice.pitch), "--", text},
                                &status);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || wav.size() < 100)
    throw Error("espeak-ng failed for voice '" + voice.voice + "' (exit status " + std::to_string(WEXITSTATUS(status)) + ")");
  fix_wav_sizes(wav);
  return decode_audio_bytes(wav, "espeak-ng (" + voice.voice + ")");
}

std::vector<std::string> load_sentences(const std::string& path) {
  std::vector<std::string> out;
  if (path.empty()) {
    for (const char* s : kBuiltinSentences) out.emplace_back(s);
    return out;
  }
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open the sentences file (" + os_error_text(errno) + ")");
  std::stringstream text;
  text << in.rdbuf();
  std::string current;
  for (char c : text.str()) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    if (c == ' ' && (current.empty() || current.back() == ' ')) continue;
    current.push_back(c);
    if (c == '.' || c == '!' || c == '?') {
      while (!current.empty() && current.front() == ' ') current.erase(current.begin());
      if (std::count(current.begin(), current.end(), ' ') >= 2) out.push_back(current);
      current.clear();
    }
  }
  if (out.empty()) throw Error(path + ": no sentences (expected text with . ! or ?)");
  return out;
}

SpeechCue speech_cue(const std::vector<float>& samples, const MatrixF& features) {
  if (features.cols() != kAudioFeatureDim) throw Error("speech cue: audio features must have 1133 columns");
  SpeechCue cue;
  cue.seconds = samples.size() / 16000.0;
  cue.onsets = detect_onsets(samples);
  std::vector<double> energy(static_cast<size_t>(features.rows()));
  for (Eigen::Index k = 0; k < features.rows(); ++k) energy[static_cast<size_t>(k)] = features(k, kAudioEnergy);
  std::vector<double> sorted = energy;
  std::sort(sorted.begin(), sorted.end());
  const double top = sorted.empty() ? 0.0 : sorted[static_cast<size_t>(0.95 * (sorted.size() - 1))];
  // The energy column is log-compressed (speech sits at 0.8–1.0 of its top); stretch it so quiet
  // syllables read ~0 and stressed ones ~1: 0 at 40 % of the 95th percentile and below, 1 at it.
  for (double& e : energy) e = top > 0 ? std::clamp((e / top - 0.4) / 0.6, 0.0, 1.0) : 0.0;
  cue.energy = std::move(energy);
  return cue;
}

}  // namespace ft
