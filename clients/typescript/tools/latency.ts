// node --experimental-websocket --experimental-wasm-modules dist/src/latency.js LOCATOR [N] [KEY]
// p50/p90/p99/max [ms] of N sequential queries through the router's remote-api WebSocket.
import { AllocsvcClient } from "../src/client.js";

const [locator = "ws/127.0.0.1:10000", n = "300", key = "solve"] = process.argv.slice(2);
const SOLVE = JSON.stringify({
  load: { mass: 10, inertia: [[0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.3]] },
  arms: [{ name: "left", grapple: { position: [0.3, 0, 0] } }, { name: "right", grapple: { position: [-0.3, 0, 0] } }],
});
const payload = key === "info" ? "{}" : SOLVE;
const client = await AllocsvcClient.open({ locator });
for (let i = 0; i < 20; i++) await client.queryRaw(key, payload);
const ms: number[] = [];
for (let i = 0; i < Number(n); i++) {
  const t = performance.now();
  const answer = await client.queryRaw(key, payload);
  ms.push(performance.now() - t);
  if (!answer.ok) throw new Error(answer.error.message);
}
ms.sort((a, b) => a - b);
const q = (p: number) => ms[Math.round((ms.length - 1) * p)].toFixed(3);
const over40 = ms.filter((x) => x > 40).length;
console.log(`typescript ${key}: n=${n} p50=${q(0.5)} p90=${q(0.9)} p99=${q(0.99)} max=${q(1)} ms, ${over40} over 40 ms`);
await client.close();
process.exit(0);
