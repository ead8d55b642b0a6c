// The shared vectors of schemas/vectors/ and their one matching rule
// (schemas/vectors.schema.json; tests/vector_cases.py is the Python twin): numbers within the
// case's absolute tolerance; arrays element-wise with equal length; objects over the expected
// keys only; strings, booleans and null only the identical value.

import { readFileSync, readdirSync } from "node:fs";
import { join } from "node:path";

import { AllocsvcClient, type Answer, ClientError } from "../src/client.js";

export const DEFAULT_TOLERANCE = 1e-9;

export interface Case {
  file: string;
  index: number;
  key: string;
  description: string;
  payload: string;
  tolerance: number;
  expect: { reply: unknown } | { error: string };
}

export function loadCases(dir: string): Case[] {
  const cases: Case[] = [];
  for (const name of readdirSync(dir).filter((n) => n.endsWith(".json")).sort()) {
    const data = JSON.parse(readFileSync(join(dir, name), "utf8"));
    const file = name.slice(0, -".json".length);
    (data.cases as Record<string, any>[]).forEach((c, index) => {
      cases.push({
        file,
        index,
        key: c.key ?? data.key,
        description: c.description ?? "",
        payload: "raw_payload" in c ? String(c.raw_payload) : JSON.stringify(c.request),
        tolerance: c.tolerance ?? DEFAULT_TOLERANCE,
        expect: c.expect,
      });
    });
  }
  return cases;
}

const show = (v: unknown) => { const s = JSON.stringify(v) ?? String(v); return s.length > 200 ? s.slice(0, 200) + "…" : s; };

/** null if `actual` matches `expected`, else where and why not. */
export function matches(expected: unknown, actual: unknown, tolerance: number, path = ""): string | null {
  const here = path || "/";
  if (typeof expected === "number") {
    if (typeof actual !== "number") return `${here}: expected a number ${expected}, got ${show(actual)}`;
    return Math.abs(actual - expected) <= tolerance ? null : `${here}: expected ${expected} ± ${tolerance}, got ${actual}`;
  }
  if (Array.isArray(expected)) {
    if (!Array.isArray(actual)) return `${here}: expected an array, got ${show(actual)}`;
    if (actual.length !== expected.length) return `${here}: expected ${expected.length} items, got ${actual.length}`;
    for (let i = 0; i < expected.length; i++) {
      const why = matches(expected[i], actual[i], tolerance, `${path}/${i}`);
      if (why) return why;
    }
    return null;
  }
  if (expected !== null && typeof expected === "object") {
    if (actual === null || typeof actual !== "object" || Array.isArray(actual)) {
      return `${here}: expected an object, got ${show(actual)}`;
    }
    for (const [key, value] of Object.entries(expected)) {
      if (!Object.prototype.hasOwnProperty.call(actual, key)) {
        return `${here}: missing key ${JSON.stringify(key)} in ${show(Object.keys(actual))}`;
      }
      const why = matches(value, (actual as Record<string, unknown>)[key], tolerance, `${path}/${key}`);
      if (why) return why;
    }
    return null;
  }
  // strings, booleans, null
  return expected === actual ? null : `${here}: expected ${show(expected)}, got ${show(actual)}`;
}

/** null if the answer is what the case expects, else why not. */
export function check(c: Case, answer: Answer): string | null {
  if ("error" in c.expect) {
    if (answer.ok) return `expected error ${c.expect.error}, got a reply: ${answer.text.slice(0, 200)}`;
    return answer.error.code === c.expect.error ? null : `expected error ${c.expect.error}, got ${answer.error.code}: ${answer.error.message}`;
  }
  if (!answer.ok) return `expected a reply, got error ${answer.error.code}: ${answer.error.message}`;
  let actual: unknown;
  try { actual = JSON.parse(answer.text); } catch (e) { return `reply is not JSON: ${e}`; }
  return matches(c.expect.reply, actual, c.tolerance);
}

export interface Summary { passed: number; failed: number; skipped: number; failures: string[] }

export function summaryLine(s: Summary): string {
  return `${s.passed} passed, ${s.failed} failed` + (s.skipped ? `, ${s.skipped} skipped` : "");
}

/** Run every case; cases whose key the service does not list in info.keys are skipped. */
export async function runVectors(client: AllocsvcClient, cases: Case[]): Promise<Summary> {
  let served: string[] | undefined;
  try { served = (await client.info()).keys; } catch { served = undefined; }
  const summary: Summary = { passed: 0, failed: 0, skipped: 0, failures: [] };
  for (const c of cases) {
    if (served && !served.includes(client.fullKey(c.key))) { summary.skipped++; continue; }
    let why: string | null;
    try {
      why = check(c, await client.queryRaw(c.key, c.payload));
    } catch (e) {
      why = e instanceof ClientError ? `no answer: ${e.message}` : String(e);
    }
    if (why) {
      summary.failed++;
      summary.failures.push(`FAIL ${c.file}[${c.index}] ${c.description}: ${why}`);
    } else {
      summary.passed++;
    }
  }
  return summary;
}
