#!/usr/bin/env bash
# Checks the two shard examples that CI cannot run on their engines with those engines' own
# validators (the Slurm one runs on a real cluster, ci/slurm-test.sh; here it gets shellcheck,
# Debian's package, as the shell script a user copies):
#   ci/shard-examples/github-matrix.yml   actionlint (the npm package `actionlint`: actionlint
#                                          compiled to WebAssembly, run with Node.js)
#   ci/shard-examples/k8s-indexed-job.yaml kubernetes-validate --strict (PyPI; the Kubernetes
#                                          OpenAPI schemas ship inside the package: no download
#                                          at run time), against its default Kubernetes version
# Each validator must also reject a copy with one mistake in it, so that a validator that
# checks nothing cannot pass. actionlint also checks the project's own workflow,
# .github/workflows/ci.yml. The tools are installed once into target/shard-validators/.
set -euo pipefail
cd "$(dirname "$0")/.."

ACTIONLINT_NPM=2.0.6
KUBERNETES_VALIDATE=1.37.0
tools=$PWD/target/shard-validators
examples=ci/shard-examples
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

for tool in node npm python3 shellcheck; do
  command -v "$tool" >/dev/null ||
    { echo "error: $tool not found (all four: ci/install-system-packages.sh)" >&2; exit 2; }
done
if [ ! -f "$tools/node_modules/actionlint/package.json" ] ||
  ! grep -q "\"version\": \"$ACTIONLINT_NPM\"" "$tools/node_modules/actionlint/package.json"; then
  npm install --silent --no-audit --no-fund --prefix "$tools" "actionlint@$ACTIONLINT_NPM"
fi
if ! "$tools/venv/bin/kubernetes-validate" --version 2>/dev/null | grep -qF "$KUBERNETES_VALIDATE"; then
  python3 -m venv "$tools/venv"
  "$tools/venv/bin/pip" install --quiet "kubernetes-validate==$KUBERNETES_VALIDATE"
fi

# actionlint FILE...: every finding as file:line:column: message [rule]; exit 1 on any.
actionlint() {
  NODE_PATH=$tools/node_modules node - "$@" <<'EOF'
const { createLinter } = require("actionlint");
const fs = require("fs");
createLinter().then((lint) => {
  let findings = 0;
  for (const path of process.argv.slice(2)) {
    for (const r of lint(fs.readFileSync(path, "utf8"), path)) {
      console.log(`${r.file}:${r.line}:${r.column}: ${r.message} [${r.kind}]`);
      findings++;
    }
  }
  process.exit(findings ? 1 : 0);
});
EOF
}
kubernetes_validate() { "$tools/venv/bin/kubernetes-validate" --strict --quiet "$@"; }

# must_reject VALIDATOR FILE: the validator fails on FILE.
must_reject() {
  if "$1" "$2" >"$scratch/out" 2>&1; then
    echo "error: $1 accepted $2, which has a mistake in it: the check checks nothing" >&2
    exit 1
  fi
  echo "$1 rejects a broken copy: $(grep -m 1 . "$scratch/out")"
}

actionlint "$examples/github-matrix.yml"
echo "actionlint $ACTIONLINT_NPM (npm): $examples/github-matrix.yml passes"
sed 's/needs: shard$/needs: shards/' "$examples/github-matrix.yml" >"$scratch/github-matrix.yml"
must_reject actionlint "$scratch/github-matrix.yml"
actionlint .github/workflows/ci.yml
echo "actionlint $ACTIONLINT_NPM (npm): .github/workflows/ci.yml passes"

kubernetes_validate "$examples/k8s-indexed-job.yaml"
echo "kubernetes-validate $KUBERNETES_VALIDATE --strict: $examples/k8s-indexed-job.yaml passes"
sed 's/^  parallelism:/  paralelism:/' "$examples/k8s-indexed-job.yaml" >"$scratch/k8s-indexed-job.yaml"
must_reject kubernetes_validate "$scratch/k8s-indexed-job.yaml"

shellcheck "$examples/slurm-array.sh"
echo "shellcheck: $examples/slurm-array.sh passes"
# shellcheck disable=SC2016 # the $ are the text to replace, not to expand
sed 's/--out "runs\/${SLURM_ARRAY_JOB_ID}\/shard-${SLURM_ARRAY_TASK_ID}"/--out runs\/$SLURM_ARRAY_JOB_ID\/shard-$SLURM_ARRAY_TASK_ID/' \
  "$examples/slurm-array.sh" >"$scratch/slurm-array.sh"
must_reject shellcheck "$scratch/slurm-array.sh"
