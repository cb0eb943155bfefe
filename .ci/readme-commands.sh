#!/usr/bin/env bash
# Every caudal command the README shows, run as written: the `$ caudal ...` lines of its text
# blocks and the `caudal ...` lines of its sh blocks (with their continuation lines). An example
# whose shown output is an error must fail with that error. They run in order in a scratch
# folder, so their outputs (data/, results/, CAL/, D/) never touch the checkout, and need
# nothing but the checkout: the data they read is made by the README's own `caudal truth`
# lines.
#
#   .ci/readme-commands.sh [CAUDAL_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
bin=$(realpath "${1:-target/debug/caudal}")
[ -x "$bin" ] || { echo "readme-commands: no caudal binary at $bin" >&2; exit 1; }

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/bin" "$scratch/work/repo"
ln -s "$bin" "$scratch/bin/caudal"
ln -s "$root/designs" "$scratch/work/repo/designs"
export PATH="$scratch/bin:$PATH"

# The README's error example reads a design whose fin taper is out of range.
printf 'base = "builtin:mcmastercarp"\n[caudal_fin]\ntaper = 2.0\n' > "$scratch/work/repo/bad.toml"

# One command a line: "ok<TAB>command" or "error<TAB>expected first line<TAB>command".
python3 - "$root/README.md" > "$scratch/commands.tsv" <<'EOF'
import sys
lines = open(sys.argv[1], encoding="utf-8").read().split("\n")
fence, i = None, 0
while i < len(lines):
    line = lines[i]
    if line.startswith("```"):
        fence = None if fence is not None else line[3:].strip()
        i += 1
        continue
    cmd = None
    if fence == "text" and line.startswith("$ caudal "):
        cmd = line[2:]
    elif fence == "sh" and line.startswith("caudal "):
        cmd = line
    if cmd is None:
        i += 1
        continue
    while cmd.rstrip().endswith("\\"):
        i += 1
        cmd = cmd.rstrip()[:-1] + " " + lines[i].strip()
    cmd = cmd.split("  #")[0].strip()
    following = lines[i + 1] if i + 1 < len(lines) else ""
    if fence == "text" and following.startswith("error: "):
        print(f"error\t{following}\t{cmd}")
    else:
        print(f"ok\t{cmd}")
    i += 1
EOF

count=$(wc -l < "$scratch/commands.tsv")
[ "$count" -ge 8 ] || { echo "readme-commands: found only $count commands in README.md" >&2; exit 1; }
cd "$scratch/work/repo"
n=0
while IFS=$'\t' read -r kind a b; do
    n=$((n + 1))
    if [ "$kind" = ok ]; then
        echo "readme-commands [$n/$count]: $a"
        started=$SECONDS
        if ! bash -c "$a" > "$scratch/out" 2> "$scratch/err"; then
            echo "readme-commands: \`$a\` failed:" >&2
            tail -n 20 "$scratch/err" >&2
            exit 1
        fi
        echo "readme-commands [$n/$count]: done in $((SECONDS - started)) s"
    else
        echo "readme-commands [$n/$count]: $b (must fail: $a)"
        if bash -c "$b" > "$scratch/out" 2> "$scratch/err"; then
            echo "readme-commands: \`$b\` succeeded; the README shows it failing" >&2
            exit 1
        fi
        got=$(head -n 1 "$scratch/err")
        [ "$got" = "$a" ] || { echo "readme-commands: \`$b\` printed \"$got\", the README shows \"$a\"" >&2; exit 1; }
    fi
done < "$scratch/commands.tsv"
echo "readme-commands: all $count README commands ran as written"
