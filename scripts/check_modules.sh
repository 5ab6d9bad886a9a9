#!/usr/bin/env bash
# Checks that the module graph in README.md ("| module | depends on |" table) is the one the
# code has: every `#include "opo/<m>/..."` of a module's headers and sources names the module
# itself or a module it depends on (directly or through others), and every dependency the
# README lists is used. Run from the repository root; exits 1 with the offending file and line.
set -euo pipefail
cd "$(dirname "$0")/.."

declare -A deps
modules=()
while IFS='|' read -r _ module depends _; do
  module=$(echo "$module" | tr -d ' `')
  depends=$(echo "$depends" | tr -d '`' | tr ',' ' ')
  [[ -z "$module" || "$module" == module || "$module" == -* ]] && continue
  modules+=("$module")
  deps[$module]=$(echo $depends | sed 's/—//')
done < <(sed -n '/^| module | depends on |/,/^$/p' README.md)
[ ${#modules[@]} -gt 0 ] || { echo "check_modules: no module table in README.md" >&2; exit 1; }

closure() {  # every module reachable from $1
  local seen=" $1 " todo=("$1")
  while [ ${#todo[@]} -gt 0 ]; do
    local m=${todo[0]}; todo=("${todo[@]:1}")
    for d in ${deps[$m]:-}; do
      [[ "$seen" == *" $d "* ]] && continue
      seen+="$d "; todo+=("$d")
    done
  done
  echo "$seen"
}

status=0
for m in "${modules[@]}"; do
  [ -d "$m" ] || { echo "check_modules: README lists '$m', which is not a folder" >&2; status=1; continue; }
  allowed=$(closure "$m")
  used=" "
  while IFS=: read -r file line inc; do
    target=$(echo "$inc" | sed -n 's|.*#include "opo/\([a-z_]*\)/.*|\1|p')
    [ -z "$target" ] && continue
    used+="$target "
    if [[ "$allowed" != *" $target "* ]]; then
      echo "$file:$line: $m includes opo/$target, which README.md does not list below it" >&2
      status=1
    fi
  done < <(grep -rn '#include "opo/' "$m" --include=*.h --include=*.cpp || true)
  for d in ${deps[$m]:-}; do
    [[ "$used" == *" $d "* ]] || { echo "check_modules: README says $m depends on $d, but $m includes nothing of it" >&2; status=1; }
  done
done
[ $status -eq 0 ] && echo "check_modules: ${#modules[@]} modules, includes match README.md" >&2
exit $status
