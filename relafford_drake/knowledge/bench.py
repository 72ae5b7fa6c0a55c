"""Latency benchmark of the knowledge module; prints measured figures.

    python -m relafford_drake.knowledge.bench [--smollm] [--repeat N]

Reports: knowledge-base load, rules reasoner cold/warm per instruction, sentence-transformer
load, relation-embedding build vs cache load, warm retrieval query (encode + similarity), and
with ``--smollm`` the embedded LLM's load and per-instruction latency.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time


def _ms(xs: list[float]) -> str:
    xs = sorted(xs)
    p95 = xs[min(len(xs) - 1, int(0.95 * len(xs)))]
    return f"median {1e3 * statistics.median(xs):.3f} ms, p95 {1e3 * p95:.3f} ms, n={len(xs)}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--smollm", action="store_true", help="also time the embedded LLM")
    ap.add_argument("--repeat", type=int, default=3, help="passes over the instruction set")
    args = ap.parse_args(argv)

    t = time.perf_counter()
    from relafford_drake.knowledge import kb as kbmod

    kb = kbmod.parse_knowledge_base(kbmod.DEFAULT_KB_PATH)
    print(f"knowledge base parse+validate: {1e3 * (time.perf_counter() - t):.1f} ms "
          f"({len(kb)} relations, {len(kb.categories)} categories)")  # fmt: skip

    from relafford_drake.knowledge.evaluate import load_eval_set
    from relafford_drake.knowledge.rules import RulesReasoner

    texts = [it.text for it in load_eval_set() if not it.expects_error]
    t = time.perf_counter()
    rules = RulesReasoner()
    rules.resolve(texts[0])
    print(f"rules reasoner build + first instruction: {1e3 * (time.perf_counter() - t):.1f} ms")
    lat = []
    for _ in range(args.repeat):
        for s in texts:
            t = time.perf_counter()
            rules.resolve(s)
            lat.append(time.perf_counter() - t)
    print(f"rules reasoner warm, per instruction: {_ms(lat)}")

    from relafford_drake.knowledge import retrieval

    t = time.perf_counter()
    model = retrieval.load_model()
    print(f"sentence-transformer load (cold, this process): {time.perf_counter() - t:.2f} s")
    with tempfile.TemporaryDirectory() as d:
        import os

        old = os.environ.get("RELAFFORD_CACHE_DIR")
        os.environ["RELAFFORD_CACHE_DIR"] = d
        t = time.perf_counter()
        r = retrieval.Retriever(kb, model=model)
        build = time.perf_counter() - t
        t = time.perf_counter()
        r2 = retrieval.Retriever(kb, model=model)
        load = time.perf_counter() - t
        if old is None:
            del os.environ["RELAFFORD_CACHE_DIR"]
        else:
            os.environ["RELAFFORD_CACHE_DIR"] = old
    assert r2.from_cache
    print(f"relation embeddings ({r.embeddings.shape[0]} texts): build {build:.2f} s, "
          f"from disk cache {1e3 * load:.1f} ms")  # fmt: skip
    for s in texts[:5]:
        r.search(s)
    lat = []
    for _ in range(args.repeat):
        for s in texts:
            t = time.perf_counter()
            r.search(s, k=5)
            lat.append(time.perf_counter() - t)
    print(f"retrieval warm query (encode + top-5): {_ms(lat)}")

    if args.smollm:
        from relafford_drake.knowledge.smollm import SmolLMReasoner

        t = time.perf_counter()
        llm = SmolLMReasoner()
        print(f"smollm reasoner build (GGUF load): {time.perf_counter() - t:.2f} s")
        lat = []
        for s in texts[:40]:
            t = time.perf_counter()
            llm.resolve(s)
            lat.append(time.perf_counter() - t)
        print(f"smollm reasoner warm, per instruction: {_ms(lat)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
