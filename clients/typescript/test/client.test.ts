// node:test suite. The matching-rule tests need nothing; the live tests need a router with the
// remote-api plugin in front of a service: ALLOCSVC_WS=ws/127.0.0.1:PORT (tests/clients sets it).
import assert from "node:assert/strict";
import { dirname, join } from "node:path";
import { test } from "node:test";
import { fileURLToPath } from "node:url";

import { AllocsvcClient, ClientError, ServiceError } from "../src/index.js";
import { loadCases, matches, runVectors, summaryLine } from "../tools/vectors.js";

const vectorDir = process.env.ALLOCSVC_VECTORS ??
  join(dirname(fileURLToPath(import.meta.url)), "..", "..", "..", "..", "schemas", "vectors");
const ws = process.env.ALLOCSVC_WS;
const live = ws ? {} : { skip: "ALLOCSVC_WS is not set (no router with remote-api to talk to)" };

test("numbers match within the tolerance", () => {
  assert.equal(matches(1, 1 + 5e-10, 1e-9), null);
  assert.notEqual(matches(1, 1 + 2e-9, 1e-9), null);
  assert.notEqual(matches(0, false, 1e-9), null);
});

test("objects match over the expected keys only; arrays need equal length", () => {
  assert.equal(matches({ a: 1 }, { a: 1, b: 2 }, 1e-9), null);
  assert.match(matches({ a: 1, c: 3 }, { a: 1 }, 1e-9) ?? "", /missing key "c"/);
  assert.notEqual(matches([1, 2], [1, 2, 3], 1e-9), null);
  assert.match(matches({ x: { y: [0, 1] } }, { x: { y: [0, 2] } }, 1e-9) ?? "", /^\/x\/y\/1:/);
});

test("strings, booleans and null match exactly", () => {
  assert.equal(matches("optimal", "optimal", 0), null);
  assert.notEqual(matches(null, 0, 1), null);
  assert.notEqual(matches(true, 1, 1), null);
});

test("the shared vectors load", () => {
  const cases = loadCases(vectorDir);
  assert.ok(cases.some((c) => c.key === "solve") && cases.some((c) => c.key === "decompose"));
});

test("solve through the router: the paper's 2/3 : 1/3 split", live, async () => {
  const client = await AllocsvcClient.open({ locator: ws! });
  try {
    const reply = await client.solve({
      id: "ts-1",
      load: { mass: 10, inertia: [[1, 0, 0], [0, 1, 0], [0, 0, 1]] },
      arms: [
        { name: "a", grapple: {}, cost: { weight: 1 } },
        { name: "b", grapple: {}, cost: { weight: 2 } },
      ],
    });
    assert.equal(reply.id, "ts-1");
    assert.equal(reply.status, "optimal");
    assert.ok(Math.abs(reply.arms[0].force[2] - (98.1 * 2) / 3) < 1e-9);
    assert.ok(Math.abs(reply.arms[1].force[2] - 98.1 / 3) < 1e-9);
  } finally {
    await client.close();
  }
});

test("an invalid request is a ServiceError with the service's code", live, async () => {
  const client = await AllocsvcClient.open({ locator: ws! });
  try {
    await assert.rejects(client.query("solve", { load: {}, arms: [], colour: 1 }), (e: unknown) => {
      assert.ok(e instanceof ServiceError);
      assert.equal(e.error.code, "invalid_request");
      return true;
    });
    const raw = await client.queryRaw("solve", '{"load": ');
    assert.equal(raw.ok, false);
    assert.equal(!raw.ok && raw.error.code, "invalid_json");
  } finally {
    await client.close();
  }
});

test("error classes are named, and the client leaves console alone", async () => {
  const service = new ServiceError({ code: "invalid_request", message: "m", path: "/load/mass" });
  assert.equal(service.name, "ServiceError");
  assert.equal(String(service), "ServiceError: invalid_request at /load/mass: m");
  const client = new ClientError("timeout", "t");
  assert.equal(client.name, "ClientError");
  assert.deepEqual(client.toJSON(), { error: { code: "timeout", message: "t" } });
  const index = await import("../src/index.js");
  assert.deepEqual(Object.keys(index).sort(), ["AllocsvcClient", "ClientError", "ServiceError"]);
  await assert.rejects(AllocsvcClient.open({ locator: "foo" }), (e: unknown) =>
    e instanceof ClientError && e.code === "invalid_argument" && /expected ws\/<host>:<port>/.test(e.message));
});

test("console.log and console.warn stay the application's through open, query and close", live, async () => {
  const { log, warn } = console;
  let ticks = 0;
  let seen = 0;
  const mine = () => { seen++; };
  console.log = mine;
  console.warn = mine;
  // The application logs all along; every one of its calls must reach its own console.log.
  const ticker = setInterval(() => { ticks++; console.log("tick"); }, 1);
  try {
    const client = await AllocsvcClient.open({ locator: ws! });
    await client.info();
    await client.close();
    await new Promise((resolve) => setTimeout(resolve, 5));
    assert.equal(console.log, mine);
    assert.equal(console.warn, mine);
  } finally {
    clearInterval(ticker);
    console.log = log;
    console.warn = warn;
  }
  assert.ok(ticks > 0 && seen >= ticks, `${ticks} ticks, ${seen} calls seen`);
});

test("invalid keys are invalid_argument at once, never retried; unencodable requests never sent", live, async () => {
  // With 4 retries, a retried failure would sleep 0.1 + 0.2 + 0.4 + 0.8 s.
  const client = await AllocsvcClient.open({ locator: ws!, retries: 4 });
  try {
    for (const [key, rule] of [["a//b", "empty chunks"], ["allocsvc/solve?x=1", "forbidden characters"], ["allocsvc/", "trailing slashes"]]) {
      const started = Date.now();
      await assert.rejects(client.queryRaw(key, "{}"), (e: unknown) => {
        assert.ok(e instanceof ClientError, String(e));
        assert.equal(e.code, "invalid_argument");
        assert.ok(e.message.includes(rule) && e.message.includes(JSON.stringify(key)), e.message);
        assert.ok(!e.message.includes(".rs:") && !e.message.includes(".cargo"), e.message);
        return true;
      });
      assert.ok(Date.now() - started < 1500, `${key}: as if retried`);
    }
    await assert.rejects(client.query("solve", { load: { mass: 10n } }), (e: unknown) =>
      e instanceof ClientError && e.code === "invalid_request");
  } finally {
    await client.close();
  }
});

test("every shared vector through the TypeScript client", live, async () => {
  const client = await AllocsvcClient.open({ locator: ws! });
  try {
    const summary = await runVectors(client, loadCases(vectorDir));
    console.log(`typescript: ${summaryLine(summary)}`);
    assert.deepEqual(summary.failures, []);
    assert.ok(summary.passed > 0);
  } finally {
    await client.close();
  }
});
