#!/usr/bin/env python3
"""Generate (or check) extra golden text-metric values for signbot::metrics::text.

    python metrics_text_golden.py --out   sdk/metrics/tests/fixtures/metrics/text_extra.json
    python metrics_text_golden.py --check sdk/metrics/tests/fixtures/metrics/text_extra.json

The primary golden values are the research vectors (fixtures/metrics/metric_vectors.json); this
script adds edge cases of the tokenizers (13a punctuation, digits, entities, dashes; zh with its
Unicode table), whitespace, Unicode case folding and corpora with empty or unmatched lines, computed
by the reference tools themselves:

* sacrebleu 2.6.0: BLEU(max_ngram_order=n, tokenize='13a', smooth_method='exp') for n = 1..4
  (with precisions, counts, totals, lengths, signature for n = 4), the same with tokenize='zh',
  BLEU(max_ngram_order=n, tokenize='none', smooth_method='floor', smooth_value=0.0,
  effective_order=True), and the tokenizers' output per line (as BLEU applies them: on the
  right-stripped line);
* rouge-score 0.1.2: mean over sentences of RougeScorer(['rougeL'], use_stemmer=False)
  .score(ref, hyp) F, P, R, x100.

--check regenerates and compares with the committed file: same keys, equal strings and integers,
floats within |a-b| <= 1e-12*max(1,|b|). Exit status 1 on any difference. Installs nothing:
run it with the interpreter of target/pyenv (scripts/test.sh builds it from
scripts/requirements-test.txt).
"""

import argparse
import importlib.metadata
import json
import sys

import sacrebleu
from rouge_score import rouge_scorer
from sacrebleu.metrics import BLEU
from sacrebleu.tokenizers.tokenizer_13a import Tokenizer13a
from sacrebleu.tokenizers.tokenizer_zh import TokenizerZh

REL_TOL = 1e-12

# name -> (hypotheses, references); one reference per hypothesis.
CASES = {
    "punct_digits": (
        ["The price is $1,000.50 (approx.)!", "It's 3.5-4 km/h, e.g. slow."],
        ["the price is $1,000.50 approx.", "It is 3.5 - 4 km/h e.g. slow"],
    ),
    "html_entities": (
        ["&quot;Hello&quot; &amp; goodbye &lt;3 &amp;lt;"],
        ['"Hello" & goodbye <3 &lt;'],
    ),
    "dash_after_digit": (
        ["2019-2020 season, well-known players, 3-- 4-x"],
        ["the 2019 - 2020 season with well-known players"],
    ),
    "periods_commas": (
        ["a.b,c 1.2,3 x. y, z.", "U.S.A. and e.g., i.e., ... ,,"],
        ["a . b , c 1.2,3 x . y , z .", "USA and e.g. i.e. ..."],
    ),
    "symbols": (
        ["a+b=c; d:e? f@g #h ~i ^j |k {l} [m] `n` \\o /p"],
        ["a + b = c ; d : e ? f @ g # h"],
    ),
    "apostrophes_quotes": (
        ["don't can't won't 'quoted' \"double\""],
        ["do not can not will not quoted double"],
    ),
    "unicode_case": (
        ["Grüße aus KÖLN, İstanbul und Straße – ÉTÉ 2024 \u212a"],
        ["grüße aus köln istanbul und strasse ete 2024 k"],
    ),
    "whitespace_variants": (
        ["  the  cat\tsat \u00a0on\u3000the mat  \u2028", "\u001fx y\u001c"],
        ["the cat sat on the mat", "x y"],
    ),
    "empty_hypothesis_in_corpus": (
        ["", "a dog runs fast", "   "],
        ["the cat", "a dog runs fast today", "nothing here"],
    ),
    "no_match": (
        ["x y z"],
        ["a b c"],
    ),
    "short_sentences": (
        ["yes", "no thanks", "ok"],
        ["yes", "no thank you", "okay then"],
    ),
    "repeated_ngrams": (
        ["the the the the cat cat", "on on on"],
        ["the cat the cat", "on the mat"],
    ),
    "longer_corpus": (
        [
            "tomorrow it will be sunny in the north and rainy in the south",
            "winds will be weak to moderate from the west",
            "in the night temperatures fall to five degrees",
            "on friday there will be showers in the mountains",
            "the weekend looks friendly and warm",
        ],
        [
            "tomorrow it will be sunny in the north while it rains in the south",
            "the wind blows weak to moderate from western directions",
            "at night temperatures drop to five degrees",
            "on friday showers are expected in the mountains",
            "the weekend will be friendly and warm",
        ],
    ),
    "zh_mixed": (
        ["我们在2020年去了北京，很好！", "it’s — fine… 「好」"],
        ["我们2020年去北京了，非常好！", "it is fine 好"],
    ),
}


def rouge_score_means(hyps, refs):
    scorer = rouge_scorer.RougeScorer(["rougeL"], use_stemmer=False)
    f = p = r = 0.0
    for h, ref in zip(hyps, refs):
        s = scorer.score(ref, h)["rougeL"]
        f += s.fmeasure
        p += s.precision
        r += s.recall
    n = len(hyps)
    return {"f": 100.0 * f / n, "p": 100.0 * p / n, "r": 100.0 * r / n}


def bleu_block(hyps, refs, **kwargs):
    scores = []
    last = None
    for n in range(1, 5):
        metric = BLEU(max_ngram_order=n, **kwargs)
        last = metric.corpus_score(hyps, [refs])
        scores.append(last.score)
    return {
        "scores": scores,
        "precisions": list(last.precisions),
        "bp": last.bp,
        "counts": list(last.counts),
        "totals": list(last.totals),
        "sys_len": last.sys_len,
        "ref_len": last.ref_len,
        "signature": str(metric.get_signature()),
    }


def generate():
    t13a, tzh = Tokenizer13a(), TokenizerZh()
    cases = {}
    for name, (hyps, refs) in CASES.items():
        cases[name] = {
            "hyp": hyps,
            "ref": refs,
            "tok_13a": {
                "hyp": [t13a(x.rstrip()) for x in hyps],
                "ref": [t13a(x.rstrip()) for x in refs],
            },
            "tok_zh": {
                "hyp": [tzh(x.rstrip()) for x in hyps],
                "ref": [tzh(x.rstrip()) for x in refs],
            },
            "bleu_13a_exp": bleu_block(hyps, refs, tokenize="13a", smooth_method="exp"),
            "bleu_zh_exp": bleu_block(hyps, refs, tokenize="zh", smooth_method="exp"),
            "bleu_none_floor0_eff": bleu_block(
                hyps,
                refs,
                tokenize="none",
                smooth_method="floor",
                smooth_value=0.0,
                effective_order=True,
            ),
            "rouge_score_rougeL": rouge_score_means(hyps, refs),
        }
    return {
        "_meta": {
            "generated_by": "scripts/golden/metrics_text_golden.py",
            "sacrebleu": sacrebleu.__version__,
            "rouge_score": importlib.metadata.version("rouge-score"),
            "notes": [
                "bleu_* blocks: scores[n-1] = BLEU(max_ngram_order=n, ...).corpus_score(hyp, [ref]).score;"
                " precisions, bp, counts, totals, lengths and signature of the n = 4 computation.",
                "tok_13a / tok_zh: the tokenizer applied to each right-stripped line.",
                "rouge_score_rougeL: mean over sentence pairs of RougeScorer(['rougeL'],"
                " use_stemmer=False).score(ref, hyp), x100.",
            ],
        },
        "cases": cases,
    }


def compare(a, b, path, out):
    if isinstance(b, dict):
        if not isinstance(a, dict) or set(a) != set(b):
            out.append(f"{path}: keys differ")
            return
        for k in b:
            compare(a[k], b[k], f"{path}.{k}", out)
    elif isinstance(b, list):
        if not isinstance(a, list) or len(a) != len(b):
            out.append(f"{path}: lists differ in length")
            return
        for i, (x, y) in enumerate(zip(a, b)):
            compare(x, y, f"{path}[{i}]", out)
    elif isinstance(b, float) or isinstance(a, float):
        if not (abs(a - b) <= REL_TOL * max(1.0, abs(b))):
            out.append(f"{path}: {a!r} vs committed {b!r}")
    elif a != b:
        out.append(f"{path}: {a!r} vs committed {b!r}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--out", help="write the fixture")
    g.add_argument("--check", help="regenerate and compare with this fixture")
    args = ap.parse_args()
    data = generate()
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=1, ensure_ascii=False, sort_keys=True)
            f.write("\n")
        print(f"wrote {args.out} ({len(data['cases'])} cases)")
        return 0
    with open(args.check, encoding="utf-8") as f:
        committed = json.load(f)
    diffs = []
    compare(data, committed, "", diffs)
    if diffs:
        print(f"{args.check} differs from what the reference tools give:", file=sys.stderr)
        for d in diffs[:50]:
            print("  " + d, file=sys.stderr)
        return 1
    print(f"{args.check}: {len(committed['cases'])} cases agree with sacrebleu and rouge-score")
    return 0


if __name__ == "__main__":
    sys.exit(main())
