// MicroPython test lane: runs the firmware's own unit tests under real
// MicroPython (the WebAssembly port from npm, a 32-bit build like an RP2040's).
//
// Loads firmware/ into the interpreter's filesystem at /fw (as `make flash`
// would copy it to the board root) and tests/firmware/ at /tests, then runs
// every test_* function of every tests/firmware/**/test_*.py file that is not
// marked `# lane: cpython`.  Prints "N passed, M failed"; exit code 1 on failure.
import { loadMicroPython } from "@micropython/micropython-webassembly-pyscript";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..", "..");
const only = process.argv.slice(2);

function walk(dir) {
  const out = [];
  for (const e of fs.readdirSync(dir, { withFileTypes: true })) {
    const p = path.join(dir, e.name);
    if (e.isDirectory()) { if (e.name !== "__pycache__") out.push(...walk(p)); }
    else if (e.name.endsWith(".py")) out.push(p);
  }
  return out.sort();
}

let out = "";
const mp = await loadMicroPython({
  heapsize: 4 * 1024 * 1024,
  stdout: (t) => { out += t + "\n"; process.stdout.write(t + "\n"); },
  stderr: (t) => process.stderr.write(t + "\n"),
});

function copyTree(src, dst) {
  for (const f of walk(src)) {
    const rel = path.relative(src, f);
    const target = path.posix.join(dst, rel.split(path.sep).join("/"));
    const parts = target.split("/").slice(1, -1);
    let cur = "";
    for (const p of parts) {
      cur += "/" + p;
      try { mp.FS.mkdir(cur); } catch (e) { /* exists */ }
    }
    mp.FS.writeFile(target, fs.readFileSync(f));
  }
}
copyTree(path.join(root, "firmware"), "/fw");
copyTree(path.join(root, "tests", "firmware"), "/tests");

const tests = walk(path.join(root, "tests", "firmware"))
  .filter((f) => path.basename(f).startsWith("test_"))
  .filter((f) => !fs.readFileSync(f, "utf8").startsWith("# lane: cpython"))
  .filter((f) => only.length === 0 || only.some((o) => f.includes(o)))
  .map((f) => "/tests/" + path.relative(path.join(root, "tests", "firmware"), f).split(path.sep).join("/"));

mp.runPython(`
import sys, gc, time
sys.path[:0] = ['/fw', '/tests']
print(sys.implementation.name, sys.version)
_passed = 0
_failed = 0
def _run_file(p):
    global _passed, _failed
    with open(p) as f:
        src = f.read()
    ns = {'__name__': p}
    try:
        exec(src, ns)
    except Exception as e:
        print('ERROR importing', p)
        sys.print_exception(e)
        _failed += 1
        return
    for name in sorted(k for k in ns if k.startswith('test_') and callable(ns[k])):
        try:
            gc.collect()
            t0 = time.ticks_ms()
            ns[name]()
            _passed += 1
            print('PASS', p, name, '(%d ms)' % time.ticks_diff(time.ticks_ms(), t0))
        except Exception as e:
            _failed += 1
            print('FAIL', p, name)
            sys.print_exception(e)
`);
for (const t of tests) mp.runPython(`_run_file(${JSON.stringify(t)})`);
const passed = mp.globals.get("_passed");
const failed = mp.globals.get("_failed");
console.log(`micropython: ${passed} passed, ${failed} failed`);
process.exit(failed === 0 && passed > 0 ? 0 : 1);
