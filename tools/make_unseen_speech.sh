#!/usr/bin/env bash
# The unseen-speech folder docs/MODEL.md measures with `freetalker eval --speech`:
#
#   tools/make_unseen_speech.sh [OUT_DIR]        # default build-model/unseen-speech
#
# - BEAT's unpaired recordings from ../shared/data/beat/wav (two speakers; no motion of them is trained on),
# - the same 11 s of one of them (4_lawrence from 30 s) twice: as recorded, and 10 dB quieter over a
#   −50 dBFS white-noise floor (another recording chain: the words are the same, the motion should be too),
# - two espeak-ng talks in voices and words the corpus does not use (en-us+m7, en-gb+f4; the corpus
#   speaks BEAT's transcripts in 15 other voice variants).
# Never the shared held-out evaluation folder: it is kept for the project's own measurement.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$repo/build-model/unseen-speech}"
mkdir -p "$out"
cp "$repo"/../shared/data/beat/wav/*.wav "$out/"
espeak-ng -v en-us+m7 -s 150 -w "$out/espeak_us_m7.wav" "Good evening everyone, and thank you for coming tonight. \
I want to tell you a story about a small town by the sea, where the fishermen leave before dawn and come home \
when the sun is already high. Nobody there believed that anything would ever change, and yet, one winter, \
everything did. The harbour froze for the first time in a hundred years."
espeak-ng -v en-gb+f4 -s 165 -w "$out/espeak_gb_f4.wav" "So what does this mean for us? First, we need to look \
at the numbers honestly. Second, we have to ask the people who actually do the work. And third, and this is the \
hard part, we must be willing to change our minds when the evidence tells us we were wrong. That is not \
weakness. That is how progress is made."
/usr/bin/python3 - "$repo/../shared/data/beat/wav/4_lawrence_0_19_19.wav" "$out" <<'PY'
import sys, wave
import numpy as np
source, out = sys.argv[1], sys.argv[2]
with wave.open(source) as w:
    rate = w.getframerate()
    x = np.frombuffer(w.readframes(w.getnframes()), dtype=np.int16).astype(np.float64) / 32768
span = x[30 * rate:41 * rate]
noise = np.random.default_rng(0).standard_normal(len(span)) * 10 ** (-50 / 20)
for name, y in (("lawrence_11s.wav", span), ("lawrence_11s_quiet_noisy.wav", span * 10 ** (-10 / 20) + noise)):
    with wave.open(f"{out}/{name}", "wb") as w:
        w.setnchannels(1), w.setsampwidth(2), w.setframerate(rate)
        w.writeframes((np.clip(y, -1, 1) * 32767).astype(np.int16).tobytes())
PY
ls "$out"
