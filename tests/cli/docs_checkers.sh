#!/usr/bin/env bash
# The documentation's own checkers fail where they should: tools/docs/run_blocks.py on a block that
# fails, a block never closed, a runnable block in another language and an unmarked Python block;
# tools/docs/check_flags.py on a flag a tool accepts that its page leaves out and on a flag no tool
# accepts. (docs.flags and docs.runnable_blocks show that they pass on the real pages.)
# Usage: docs_checkers.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -u
source_dir=$1
build=$2
work=$3
rm -rf "$work" && mkdir -p "$work/pages"
failures=0
source "$(dirname "$0")/lib.sh"  # fail, expect
blocks=(/usr/bin/python3 "$source_dir/tools/docs/run_blocks.py" --build "$build" --work "$work/run")

printf '# ok\n\n<!-- runnable -->\n```sh\ntest -d datasets && echo fine\n```\n\n<!-- runnable -->\n```python\nprint(1 + 1)\n```\n' \
  > "$work/pages/good.md"
expect 0 'ok .*good.md:4 \(sh\)' -- "${blocks[@]}" "$work/pages/good.md"
printf '# fails\n\n<!-- runnable -->\n```sh\necho before\nfalse\n```\n' > "$work/pages/fails.md"
expect 1 'fails.md:4: the sh block exited 1' -- "${blocks[@]}" "$work/pages/fails.md"
printf '# open\n\n```sh\necho never closed\n' > "$work/pages/open.md"
expect 1 'open.md:3: a code block that is never closed' -- "${blocks[@]}" "$work/pages/open.md"
printf '# text\n\n<!-- runnable -->\n```text\nhello\n```\n' > "$work/pages/text.md"
expect 1 "text.md:4: a runnable block must be sh, bash or python, not 'text'" -- "${blocks[@]}" "$work/pages/text.md"
mkdir -p "$work/site" && printf '# py\n\n```python\nprint(1)\n```\n\n<!-- not runnable: it needs a robot -->\n```python\nrobot()\n```\n' \
  > "$work/site/py.md"
expect 1 'py.md:3: a Python block neither runnable nor marked' -- "${blocks[@]}" --python-checked "$work/site" "$work/pages/good.md"
grep -q 'py.md:8' <<< "$("${blocks[@]}" --python-checked "$work/site" "$work/pages/good.md" 2>&1)" &&
  fail "a Python block marked not runnable, with its reason, was reported"

# check_flags on a copy of the pages: gp-fit's page without --torque-offset, and a flag no tool has.
cp -r "$source_dir/docs" "$work/docs"
sed -i 's/--torque-offset/--tq/g' "$work/docs/reference/tools/gp-fit.md"
echo 'Run `gp-fit --no-such-flag` here.' >> "$work/docs/how-to/long-logs.md"
flags=(/usr/bin/python3 "$source_dir/tools/docs/check_flags.py" --build "$build" --docs "$work/docs")
expect 1 'gp-fit accepts --torque-offset, which its page does not name' -- "${flags[@]}"
expect 1 'long-logs.md:[0-9]+: --no-such-flag is not a flag of any gpcomp tool' -- "${flags[@]}"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
