#!/usr/bin/env python3
"""Export OpenAI CLIP's text tower as TorchScript for FreeTalker's optional `clip` text encoder.

FreeTalker conditions on CLIP ViT-B/32 text features (the paper and its code call
``clip.tokenize(caption, context_length=22, truncate=True)``, zero-pad to 77 and run ``encode_text``).
No CLIP weights can be downloaded where FreeTalker is built, so this script is run once by the user, on a
machine with internet, and its output folder is handed to FreeTalker:

    pip install torch ftfy regex git+https://github.com/openai/CLIP.git
    python tools/export_clip.py --out-dir clip-export/

It writes, into --out-dir:

``clip_text_tower.pt``
    a TorchScript module: ``forward(tokens: int64 [B, 77]) -> float32 [B, 512]``. Same computation as
    CLIP's ``encode_text``: token embedding + positional embedding, the causal transformer, ``ln_final``,
    the features at each row's end-of-text token (the row's largest id, 49407), times ``text_projection``.
    It runs in float32 on the CPU whatever device exported it; the C++ engine moves it where it needs it.
``bpe_simple_vocab_16e6.txt.gz``
    CLIP's BPE merges, copied from the installed ``clip`` package; ``ft::ClipTokenizer`` reads it.
``clip_reference.json``
    official token ids (context 22, truncated, padded to 77) and the first features for a few captions, so
    FreeTalker's torch-free tokenizer and the exported module can be checked against CLIP itself.

The script checks the traced module against ``model.encode_text`` for several batch sizes before saving.
It is not run in FreeTalker's build or tests (it needs the internet and the weights' download).
"""

import argparse
import hashlib
import json
import os
import shutil
import sys

CONTEXT_LENGTH = 77   # CLIP's positional embedding has exactly this many rows
PAPER_CONTEXT = 22    # FreeTalker: sot + at most 20 BPE tokens + eot
CHECK_CAPTIONS = [
    "a photo of a cat",
    "A person walks forward, then turns around and waves both hands.",
    "the person's left arm is raised",
    "",
    "someone is dancing energetically while jumping up and down on the spot, with arms flailing wildly "
    "and legs kicking out to the sides repeatedly",  # longer than 20 tokens: exercises truncation
]


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", default="ViT-B/32", help="CLIP model name (FreeTalker uses ViT-B/32)")
    p.add_argument("--out-dir", default=".", help="folder for clip_text_tower.pt and the vocabulary")
    p.add_argument("--download-root", default=None, help="where clip.load caches the weights")
    return p.parse_args(argv)


def build_text_tower(torch, model):
    """Wraps CLIP's text modules only: without the image tower the file is ~250 MB instead of ~600 MB."""

    class ClipTextTower(torch.nn.Module):
        def __init__(self, clip_model):
            super().__init__()
            self.token_embedding = clip_model.token_embedding
            self.positional_embedding = clip_model.positional_embedding
            self.transformer = clip_model.transformer  # carries its own causal attention mask
            self.ln_final = clip_model.ln_final
            self.text_projection = clip_model.text_projection

        def forward(self, tokens):
            h = self.token_embedding(tokens) + self.positional_embedding  # [B, 77, width]
            # CLIP's transformer takes (sequence, batch, width).
            h = self.transformer(h.permute(1, 0, 2)).permute(1, 0, 2)
            h = self.ln_final(h)
            # End-of-text has the largest id, so argmax finds it even in zero-padded rows. gather (rather than
            # indexing with an arange) keeps the traced graph valid for any batch size.
            eot = tokens.argmax(dim=-1)
            index = eot.view(-1, 1, 1).expand(-1, 1, h.shape[-1])
            pooled = h.gather(1, index).squeeze(1)
            return (pooled @ self.text_projection).float()

    return ClipTextTower(model).float().eval()


def paper_tokens(clip, torch, captions):
    """clip.tokenize as FreeTalker calls it: context 22 with truncation, then zeros up to 77."""
    short = clip.tokenize(captions, context_length=PAPER_CONTEXT, truncate=True).long()
    padded = torch.zeros(len(captions), CONTEXT_LENGTH, dtype=torch.long)
    padded[:, :PAPER_CONTEXT] = short
    return padded


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def main(argv):
    args = parse_args(argv)
    try:
        import torch
        import clip
        from clip.simple_tokenizer import SimpleTokenizer
    except ImportError as e:
        sys.exit(f"export_clip.py: needs torch and OpenAI's clip package ({e}); see the docstring")

    os.makedirs(args.out_dir, exist_ok=True)
    # jit=False gives the plain nn.Module; on the CPU clip.load already returns float32 weights.
    model, _ = clip.load(args.model, device="cpu", jit=False, download_root=args.download_root)
    model = model.float().eval()
    for p in model.parameters():
        p.requires_grad_(False)
    tower = build_text_tower(torch, model)

    tokens = paper_tokens(clip, torch, CHECK_CAPTIONS)
    with torch.no_grad():
        traced = torch.jit.trace(tower, tokens[:2])
        expected = model.encode_text(tokens).float()
        for batch in (tokens[:1], tokens[:3], tokens):  # batch sizes the trace never saw
            got = traced(batch)
            want = expected[: batch.shape[0]]
            if got.dtype != torch.float32 or got.shape != (batch.shape[0], want.shape[1]):
                sys.exit(f"export_clip.py: traced output is {got.dtype} {tuple(got.shape)}, expected float32")
            err = (got - want).abs().max().item()
            if err > 1e-4:
                sys.exit(f"export_clip.py: traced tower differs from encode_text by {err:g}")

    tower_path = os.path.join(args.out_dir, "clip_text_tower.pt")
    traced.save(tower_path)
    reloaded = torch.jit.load(tower_path)
    with torch.no_grad():
        features = reloaded(tokens)
    if (features - expected).abs().max().item() > 1e-4:
        sys.exit(f"export_clip.py: {tower_path} does not reproduce encode_text after reloading")

    vocab_src = os.path.join(os.path.dirname(clip.__file__), "bpe_simple_vocab_16e6.txt.gz")
    if not os.path.isfile(vocab_src):
        sys.exit(f"export_clip.py: the clip package has no vocabulary at {vocab_src}")
    vocab_path = os.path.join(args.out_dir, "bpe_simple_vocab_16e6.txt.gz")
    shutil.copyfile(vocab_src, vocab_path)

    bpe = SimpleTokenizer(vocab_src)  # the official tokenizer, ftfy included
    reference = {
        "model": args.model,
        "context_length": CONTEXT_LENGTH,
        "paper_context_length": PAPER_CONTEXT,
        "feature_dim": int(features.shape[1]),
        "torch_version": torch.__version__,
        "files": {
            "clip_text_tower.pt": sha256(tower_path),
            "bpe_simple_vocab_16e6.txt.gz": sha256(vocab_path),
        },
        "captions": [
            {
                "text": text,
                "bpe_ids": bpe.encode(text),
                "tokens": tokens[i].tolist(),
                "features_head": [round(v, 6) for v in features[i, :8].tolist()],
                "features_norm": round(features[i].norm().item(), 6),
            }
            for i, text in enumerate(CHECK_CAPTIONS)
        ],
    }
    with open(os.path.join(args.out_dir, "clip_reference.json"), "w", encoding="utf-8") as f:
        json.dump(reference, f, indent=1, ensure_ascii=False)
    print(f"wrote {tower_path} ({os.path.getsize(tower_path) / 1e6:.0f} MB), {vocab_path} and clip_reference.json")


if __name__ == "__main__":
    main(sys.argv[1:])
