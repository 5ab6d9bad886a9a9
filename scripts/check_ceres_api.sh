#!/usr/bin/env bash
# Checks that opo names only Ceres API present in both Ceres 2.1 (Debian 12) and 2.2 (Debian 13,
# Ubuntu 24.04): no ceres::internal, and none of what 2.2 removed (CXSparse, local
# parameterizations). Run from anywhere; exits 1 with the offending file and line.
set -euo pipefail
cd "$(dirname "$0")/.."
pattern='ceres::internal|CX_SPARSE|CXSPARSE|LocalParameterization|SetParameterization|GetParameterization|ceres::AutoDiffLocalParameterization|HomogeneousVectorParameterization|ceres::QuaternionParameterization|EigenQuaternionParameterization|ProductParameterization|SubsetParameterization'
if hits=$(grep -rnE "$pattern" --include='*.cpp' --include='*.h' --include='*.hpp' \
            core robot perception datasets tracking mapping slam planning active sim eval apps bench tests); then
  echo "check_ceres_api: Ceres API missing from 2.2 or internal to it:" >&2
  echo "$hits" >&2
  exit 1
fi
echo "check_ceres_api: only the public API of Ceres 2.1 and 2.2"
