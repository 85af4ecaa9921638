#!/usr/bin/env bash
# tools/calib-gate --seeds 2: on every fit the heading error against the gyro (what the gate of
# insole calibrate reads) is within 0.3 deg of the true heading error without its mean, and each
# fold's gate accepts the other seed's clean-field fit and refuses its four disturbed ones.
set -uo pipefail
TOOL=$1; D=$2; rm -rf "$D"; mkdir -p "$D"
"$TOOL" --seeds 2 --methods ellipse -o "$D" > "$D/out.txt" 2>&1 || { cat "$D/out.txt"; echo "FAIL calib-gate exited non-zero"; exit 1; }
cat "$D/out.txt"
python3 - "$D/out.txt" <<'PY'
import sys
rows = [l.split('|')[1:-1] for l in open(sys.argv[1]) if l.startswith('| ellipse |')]
assert len(rows) == 5, 'expected 5 ellipse rows (clean and four presets), got %d' % len(rows)
for r in rows:
    gap = float(r[6])
    assert gap <= 0.3, '%s: the gyro-referenced error is %.2f deg off the true one (bound 0.3)' % (r[1].strip(), gap)
folds = [l.split('|')[1:-1] for l in open(sys.argv[1]) if l.startswith('| 1-1 |') or l.startswith('| 2-2 |')]
assert len(folds) == 2, 'expected two fold rows'
for f in folds:
    assert f[4].strip() == '1/1' and f[5].strip() == '4/4', 'fold %s misclassifies the other seed: %s' % (f[0].strip(), '|'.join(f))
print('ok: gyro-referenced heading error tracks the truth; both folds classify the other seed')
PY
