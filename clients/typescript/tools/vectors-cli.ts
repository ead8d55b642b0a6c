// node --experimental-websocket dist/src/vectors-cli.js [--locator ws/127.0.0.1:10000] [--dir D]
// Prints FAIL lines, then "typescript: N passed, M failed"; exit 0 only if none failed.
// Defaults: $ALLOCSVC_WS, $ALLOCSVC_VECTORS (else schemas/vectors of this checkout).

import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

import { AllocsvcClient } from "../src/client.js";
import { loadCases, runVectors, summaryLine } from "./vectors.js";

const args = process.argv.slice(2);
const flag = (name: string) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : undefined; };
const locator = flag("--locator") ?? process.env.ALLOCSVC_WS ?? "ws/127.0.0.1:10000";
const here = dirname(fileURLToPath(import.meta.url));
const dir = flag("--dir") ?? process.env.ALLOCSVC_VECTORS ?? join(here, "..", "..", "..", "..", "schemas", "vectors");
const label = flag("--label") ?? "typescript";

const cases = loadCases(dir);
let client: AllocsvcClient;
try {
  client = await AllocsvcClient.open({ locator, prefix: process.env.ALLOCSVC_PREFIX });
} catch (e) {
  console.error(`allocsvc vectors: ${e}`);
  console.log(`${label}: 0 passed, ${cases.length} failed`);
  process.exit(1);
}
const started = Date.now();
const summary = await runVectors(client, cases);
for (const line of summary.failures) console.log(line);
console.error(`allocsvc vectors: ${cases.length} cases in ${((Date.now() - started) / 1000).toFixed(2)} s`);
console.log(`${label}: ${summaryLine(summary)}`);
await client.close();
process.exit(summary.failed === 0 && summary.passed > 0 ? 0 : 1);
