#!/usr/bin/env node
// The offline check must catch what a cluster would reject: each mutation of deploy/k8s below
// must make check-k8s.js fail with the expected message, and the unmodified folder must pass.
//   node tests/deploy/check-k8s-mutations.js DEPLOY_K8S_DIR FAEP_BIN
"use strict";
const fs = require("fs");
const os = require("os");
const path = require("path");
const { spawnSync } = require("child_process");

const [dir, faepBin] = process.argv.slice(2);
const checker = path.join(__dirname, "check-k8s.js");
const mutations = [
  { name: "typo in a Deployment field", file: "deployment.yaml", from: "  replicas: 3", to: "  replica: 3", expect: 'unknown field "replica"' },
  { name: "typo in a container field", file: "deployment.yaml", from: "imagePullPolicy:", to: "imagePullPolicyy:", expect: 'unknown field "imagePullPolicyy"' },
  { name: "port as a string", file: "deployment.yaml", from: "containerPort: 7447", to: 'containerPort: "x7447"', expect: "containerPort must be integer" },
  { name: "unknown faep serve option", file: "deployment.yaml", from: "- --state-dir", to: "- --state-directory", expect: "unknown option --state-directory" },
  { name: "unknown faep health option", file: "deployment.yaml", from: '"health", "--ready"', to: '"health", "--readyy"', expect: "unknown option --readyy" },
  { name: "bad faep.toml key", file: "configmap.yaml", from: "max-sessions = 8", to: "max-session = 8", expect: "faep serve --config refused it" },
  { name: "state volume not shared", file: "pvc.yaml", from: '["ReadWriteMany"]', to: '["ReadWriteOnce"]', expect: "must be ReadWriteMany" },
  { name: "Service selects no pod", file: "service.yaml", from: "app.kubernetes.io/component: planner", to: "app.kubernetes.io/component: other", expect: "Service selector matches no pod" },
  { name: "missing ConfigMap", file: "deployment.yaml", from: "name: faep-config", to: "name: faep-cfg", expect: "no ConfigMap faep-cfg" },
];

function run(folder) {
  return spawnSync("node", [checker, folder, faepBin], { encoding: "utf8" });
}

let bad = 0;
const clean = run(dir);
if (clean.status !== 0) {
  console.error(`FAIL the unmodified ${dir} does not pass:\n${clean.stderr}`);
  bad++;
}
for (const m of mutations) {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), "faep-k8s-mut-"));
  for (const f of fs.readdirSync(dir)) fs.copyFileSync(path.join(dir, f), path.join(tmp, f));
  const text = fs.readFileSync(path.join(tmp, m.file), "utf8");
  if (!text.includes(m.from)) {
    console.error(`FAIL ${m.name}: "${m.from}" not found in ${m.file} (update this test)`);
    bad++;
    continue;
  }
  fs.writeFileSync(path.join(tmp, m.file), text.replace(m.from, m.to));
  const r = run(tmp);
  fs.rmSync(tmp, { recursive: true, force: true });
  if (r.status === 0 || !r.stderr.includes(m.expect)) {
    console.error(`FAIL ${m.name}: expected a failure with "${m.expect}", got status ${r.status}:\n${r.stderr}`);
    bad++;
  } else {
    console.log(`ok   ${m.name}`);
  }
}
process.exit(bad ? 1 : 0);
