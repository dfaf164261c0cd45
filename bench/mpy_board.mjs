// Shared by the MicroPython benchmarks: MicroPython 1.27 (WebAssembly port) with firmware/
// at /fw and tests/firmware/ (the allocation-free fakes) at /tests in its filesystem.
import { loadMicroPython } from "@micropython/micropython-webassembly-pyscript";
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

export async function loadFirmware() {
  const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "..");
  const mp = await loadMicroPython({ stdout: (t) => process.stdout.write(t + "\n") });
  const cp = (src, dst) => {
    for (const e of fs.readdirSync(src, { withFileTypes: true })) {
      const s = path.join(src, e.name), d = dst + "/" + e.name;
      if (e.isDirectory()) { if (e.name !== "__pycache__") { try { mp.FS.mkdir(d); } catch (x) {} cp(s, d); } }
      else if (e.name.endsWith(".py")) mp.FS.writeFile(d, fs.readFileSync(s));
    }
  };
  mp.FS.mkdir("/fw"); mp.FS.mkdir("/tests");
  cp(path.join(root, "firmware"), "/fw"); cp(path.join(root, "tests", "firmware"), "/tests");
  return mp;
}
