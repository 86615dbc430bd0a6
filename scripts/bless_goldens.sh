#!/usr/bin/env bash
# Regenerates the golden plan folders (crates/mcplan-cli/tests/golden/) from the current code.
# Run it only when a change moves the plans on purpose, and say in the commit what changed in
# them and why (crates/mcplan-cli/tests/golden.rs states what is compared, and how closely).
set -euo pipefail
cd "$(dirname "$0")/.."
MCPLAN_BLESS=1 cargo test --locked -p mcplan-cli --test golden -- --nocapture the_shipped_scenes_plan_as_their_goldens
git status --short crates/mcplan-cli/tests/golden
