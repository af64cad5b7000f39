#!/usr/bin/env node
// Offline check of deploy/k8s (no cluster): every object validates against its Kubernetes schema
// (kubernetes-models), no field is unknown to the schema (what kubectl's strict validation rejects),
// the objects refer to each other correctly, and the faep command lines, probes and the ConfigMap's
// faep.toml are accepted by the faep binary itself.
//   node tests/deploy/check-k8s.js DEPLOY_K8S_DIR FAEP_BIN
"use strict";
const fs = require("fs");
const path = require("path");
const { execFileSync, spawn } = require("child_process");
let yaml;
try {
  yaml = require("js-yaml");
  require.resolve("kubernetes-models/package.json");
} catch (e) {
  console.error("check-k8s: the npm packages are missing: run scripts/install-deps (npm ci --prefix tests/deploy)");
  process.exit(1);
}

const [dir, faepBin] = process.argv.slice(2);
if (!dir || !faepBin) {
  console.error("usage: check-k8s.js DEPLOY_K8S_DIR FAEP_BIN");
  process.exit(2);
}
const failures = [];
const fail = (where, what) => failures.push(`${where}: ${what}`);

// --- unknown fields: walk an object beside the model's TypeScript declarations ---
const modelsRoot = path.dirname(require.resolve("kubernetes-models/package.json"));
const nodeModules = path.dirname(modelsRoot);
const declCache = new Map();

// The properties of the interface declared in FILE (name -> type text), with its imports;
// null when the file declares a plain type alias (a scalar such as IntOrString or Quantity).
function declarations(file) {
  if (declCache.has(file)) return declCache.get(file);
  const text = fs.readFileSync(file, "utf8");
  const imports = new Map();
  for (const m of text.matchAll(/import \{ ([^}]+) \} from "([^"]+)";/g)) {
    for (const name of m[1].split(",").map((s) => s.trim())) imports.set(name, m[2]);
  }
  const start = text.search(/export interface \w+( extends [\w, ]+)? \{/);
  let result = null;
  if (start >= 0) {
    const header = text.slice(start, text.indexOf("{", start));
    const props = new Map();
    if (/extends .*TypeMeta/.test(header)) {
      props.set("apiVersion", "string");
      props.set("kind", "string");
    }
    // Property lines are indented by 4 spaces inside the first interface, which ends at "}" in column 0.
    const body = text.slice(text.indexOf("{", start) + 1, text.indexOf("\n}", start));
    for (const m of body.matchAll(/^ {4}"([^"]+)"\??: (.*)$/gm)) props.set(m[1], m[2].replace(/;$/, ""));
    result = { file, props, imports };
  }
  declCache.set(file, result);
  return result;
}

function resolveImport(fromFile, spec) {
  const base = spec.startsWith(".") ? path.resolve(path.dirname(fromFile), spec) : path.join(nodeModules, spec);
  return base + ".d.ts";
}

function checkFields(value, decl, where) {
  if (!decl || value === null || typeof value !== "object" || Array.isArray(value)) return;
  for (const [key, child] of Object.entries(value)) {
    if (!decl.props.has(key)) {
      fail(where, `unknown field "${key}" (known: ${[...decl.props.keys()].join(", ")})`);
      continue;
    }
    let type = decl.props.get(key);
    let items = false;
    const arr = type.match(/^Array<(\w+)>$/);
    if (arr) {
      type = arr[1];
      items = true;
    }
    if (!/^I\w+$/.test(type) || !decl.imports.has(type)) continue;  // scalar, map or union
    const childDecl = declarations(resolveImport(decl.file, decl.imports.get(type)));
    if (items && Array.isArray(child)) child.forEach((c, i) => checkFields(c, childDecl, `${where}.${key}[${i}]`));
    else checkFields(child, childDecl, `${where}.${key}`);
  }
}

// --- schema validation ---
function modelFile(apiVersion, kind) {
  const group = apiVersion.includes("/") ? apiVersion : `v1`;
  const rel = apiVersion.includes("/") ? `${group}/${kind}` : `v1/${kind}`;
  return path.join(modelsRoot, rel);
}

function validate(obj, where) {
  const file = modelFile(obj.apiVersion, obj.kind);
  if (!fs.existsSync(file + ".js")) return fail(where, `no schema for ${obj.apiVersion} ${obj.kind}`);
  const Model = require(file)[obj.kind];
  try {
    new Model(obj).validate();
  } catch (e) {
    fail(where, `schema: ${e.message}`);
  }
  checkFields(obj, declarations(file + ".d.ts"), `${where} ${obj.kind}`);
}

// --- load ---
const objects = [];
const files = fs.readdirSync(dir).filter((f) => f.endsWith(".yaml")).sort();
let kustomization = null;
for (const f of files) {
  const docs = yaml.loadAll(fs.readFileSync(path.join(dir, f), "utf8")).filter((d) => d);
  for (const d of docs) {
    if (d.kind === "Kustomization") kustomization = { file: f, doc: d };
    else objects.push({ file: f, obj: d });
  }
}
for (const { file, obj } of objects) validate(obj, file);

const byKind = (kind) => objects.filter((o) => o.obj.kind === kind);
const named = (kind, name) => byKind(kind).find((o) => o.obj.metadata && o.obj.metadata.name === name);

// --- cross references ---
if (!kustomization) fail("kustomization.yaml", "missing");
else {
  for (const r of kustomization.doc.resources || []) {
    if (!files.includes(r)) fail(kustomization.file, `resource ${r} does not exist`);
  }
  for (const f of files) {
    if (f !== kustomization.file && !f.includes("example") && !(kustomization.doc.resources || []).includes(f)) {
      fail(kustomization.file, `${f} is not listed in resources`);
    }
  }
}
const matches = (selector, labels) => Object.entries(selector || {}).every(([k, v]) => labels && labels[k] === v);
const deployments = byKind("Deployment");
if (deployments.length !== 1) fail(dir, `expected one Deployment, found ${deployments.length}`);
for (const { file, obj } of deployments) {
  const where = `${file} ${obj.metadata.name}`;
  const pod = obj.spec.template;
  const labels = pod.metadata.labels;
  if (!matches(obj.spec.selector.matchLabels, labels)) fail(where, "spec.selector does not match the pod labels");
  for (const s of byKind("Service")) {
    if (!matches(s.obj.spec.selector, labels)) fail(s.file, "Service selector matches no pod of the Deployment");
    for (const p of s.obj.spec.ports) {
      const ok = pod.spec.containers.some((c) => (c.ports || []).some((cp) => cp.name === p.targetPort || cp.containerPort === p.targetPort));
      if (!ok) fail(s.file, `targetPort ${p.targetPort} is no container port`);
    }
  }
  for (const p of byKind("PodDisruptionBudget")) {
    if (!matches(p.obj.spec.selector.matchLabels, labels)) fail(p.file, "PodDisruptionBudget selector matches no pod");
  }
  const volumes = new Map((pod.spec.volumes || []).map((v) => [v.name, v]));
  for (const v of volumes.values()) {
    if (v.configMap && !named("ConfigMap", v.configMap.name)) fail(where, `volume ${v.name}: no ConfigMap ${v.configMap.name}`);
    if (v.secret && !named("Secret", v.secret.secretName)) fail(where, `volume ${v.name}: no Secret ${v.secret.secretName}`);
    if (v.persistentVolumeClaim) {
      const pvc = named("PersistentVolumeClaim", v.persistentVolumeClaim.claimName);
      if (!pvc) fail(where, `volume ${v.name}: no PersistentVolumeClaim ${v.persistentVolumeClaim.claimName}`);
      else if (!pvc.obj.spec.accessModes.includes("ReadWriteMany")) {
        fail(pvc.file, "the shared state volume must be ReadWriteMany (pods on several nodes mount it)");
      }
    }
  }
  for (const c of pod.spec.containers) {
    for (const m of c.volumeMounts || []) if (!volumes.has(m.name)) fail(where, `volumeMount ${m.name}: no such volume`);
    const r = c.resources || {};
    if (!r.requests || !r.requests.cpu || !r.requests.memory) fail(where, `container ${c.name}: cpu and memory requests are required`);
    for (const probe of ["livenessProbe", "readinessProbe"]) if (!c[probe]) fail(where, `container ${c.name}: no ${probe}`);
    checkFaepCommand([...(c.command || []).slice(1), ...(c.args || [])], `${where} container ${c.name} args`);
    for (const probe of ["startupProbe", "livenessProbe", "readinessProbe"]) {
      if (c[probe] && c[probe].exec) checkFaepCommand(c[probe].exec.command.slice(1), `${where} ${probe}`);
    }
  }
}

// A faep command line: the subcommand exists and every --flag is one of its options (from --help).
function checkFaepCommand(argv, where) {
  const sub = argv[0];
  let help;
  try {
    help = execFileSync(faepBin, [sub, "--help"], { encoding: "utf8" });
  } catch (e) {
    return fail(where, `faep ${sub}: no such subcommand`);
  }
  for (const a of argv.filter((x) => x.startsWith("--"))) {
    const flag = a.split("=")[0];
    if (!new RegExp(`(^|[\\s,])${flag.replace(/-/g, "\\-")}(\\b|[\\s,=])`, "m").test(help)) {
      fail(where, `faep ${sub}: unknown option ${flag}`);
    }
  }
}

// The ConfigMap's faep.toml must be accepted by `faep serve --config` (it starts and listens).
async function checkConfig() {
  const cm = named("ConfigMap", "faep-config");
  if (!cm || !cm.obj.data || !cm.obj.data["faep.toml"]) return fail("configmap.yaml", "no faep-config with faep.toml");
  const tmp = fs.mkdtempSync(path.join(require("os").tmpdir(), "faep-k8s-"));
  const file = path.join(tmp, "faep.toml");
  fs.writeFileSync(file, cm.obj.data["faep.toml"]);
  await new Promise((resolve) => {
    const p = spawn(faepBin, ["serve", "--config", file, "--listen", "127.0.0.1:0"], { stdio: ["ignore", "pipe", "pipe"] });
    let out = "";
    let err = "";
    const timer = setTimeout(() => p.kill("SIGKILL"), 20000);
    p.stdout.on("data", (d) => {
      out += d;
      if (/listening/.test(out)) p.kill("SIGTERM");
    });
    p.stderr.on("data", (d) => (err += d));
    p.on("exit", () => {
      clearTimeout(timer);
      if (!/listening/.test(out)) fail("configmap.yaml faep.toml", `faep serve --config refused it: ${err.trim()}`);
      fs.rmSync(tmp, { recursive: true, force: true });
      resolve();
    });
  });
}

checkConfig().then(() => {
  if (failures.length) {
    console.error(failures.map((f) => "FAIL " + f).join("\n"));
    process.exit(1);
  }
  console.log(`deploy/k8s: ${objects.length} objects in ${files.length} files valid`);
});
