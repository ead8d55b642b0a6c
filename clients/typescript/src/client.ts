// allocsvc over zenoh-ts: a WebSocket to zenohd's remote-api plugin, which queries the service.
//
// Like the Rust client: target BEST_MATCHING (the service's queryables are complete, so each
// query goes to one instance), consolidation NONE (the first reply is handed over as soon as it
// arrives), first reply wins; a timeout or a missing service is retried (operations are pure),
// an error reply from the service is final.

import {
  Config, ConsolidationMode, Duration, Encoding, QueryTarget, ReplyError, Sample, Session, open,
} from "@eclipse-zenoh/zenoh-ts";

import type {
  DecomposeReply, DecomposeRequest, ErrorBody, InfoReply, SolveReply, SolveRequest,
} from "./types.js";

export interface ClientOptions {
  /** remote-api WebSocket locator, e.g. "ws/127.0.0.1:10000". */
  locator: string;
  /** Key prefix of the service; default "allocsvc". */
  prefix?: string;
  /** Time one attempt of a query may take [ms]; default 10000. */
  timeoutMs?: number;
  /** Further attempts after a timeout or a missing service; default 2. */
  retries?: number;
  /** Pause before the first retry, doubled each time [ms]; default 100. */
  backoffMs?: number;
}

/** A query that got no answer (client-side codes: timeout, no_service, transport, bad_reply). */
export class ClientError extends Error {
  constructor(readonly code: string, message: string) {
    super(`${code}: ${message}`);
  }
  toJSON(): { error: ErrorBody } {
    return { error: { code: this.code, message: this.message } };
  }
}

/** The service's error reply (invalid_json, invalid_request, ...). */
export class ServiceError extends Error {
  constructor(readonly error: ErrorBody) {
    super(`${error.code}: ${error.message}`);
  }
}

/** The outcome of a query that reached the service. */
export type Answer = { ok: true; text: string } | { ok: false; error: ErrorBody };

const sleep = (ms: number) => new Promise((resolve) => setTimeout(resolve, ms));

/** zenoh-ts logs its connection on stdout/stderr; keep our output to what we print. */
async function quietly<T>(f: () => Promise<T>): Promise<T> {
  const { log, warn } = console;
  console.log = () => {};
  console.warn = () => {};
  try {
    return await f();
  } finally {
    console.log = log;
    console.warn = warn;
  }
}

export class AllocsvcClient {
  private constructor(
    private readonly session: Session,
    readonly prefix: string,
    readonly timeoutMs: number,
    readonly retries: number,
    readonly backoffMs: number,
  ) {}

  static async open(options: ClientOptions): Promise<AllocsvcClient> {
    if (typeof WebSocket === "undefined") {
      throw new ClientError("transport", "no global WebSocket: run node with --experimental-websocket (Node 20) or Node >= 22");
    }
    let session: Session;
    try {
      session = await quietly(() => open(new Config(options.locator)));
    } catch (e) {
      throw new ClientError("transport", `cannot open ${options.locator}: ${e}`);
    }
    return new AllocsvcClient(
      session,
      (options.prefix ?? "allocsvc").replace(/^\/+|\/+$/g, ""),
      options.timeoutMs ?? 10000,
      options.retries ?? 2,
      options.backoffMs ?? 100,
    );
  }

  /** `<prefix>/<key>`, or `key` itself when it holds a "/". */
  fullKey(key: string): string {
    return key.includes("/") ? key : `${this.prefix}/${key}`;
  }

  /** Send `payload` (JSON text, sent as is) with retries; throws ClientError when no answer. */
  async queryRaw(key: string, payload: string | Uint8Array): Promise<Answer> {
    for (let attempt = 0; ; attempt++) {
      try {
        return await this.attempt(this.fullKey(key), payload);
      } catch (e) {
        const retryable = e instanceof ClientError && e.code !== "bad_reply";
        if (!retryable || attempt >= this.retries) throw e;
        await sleep(this.backoffMs * 2 ** attempt);
      }
    }
  }

  private async attempt(key: string, payload: string | Uint8Array): Promise<Answer> {
    const started = Date.now();
    let receiver;
    try {
      receiver = await this.session.get(key, {
        payload: typeof payload === "string" ? new TextEncoder().encode(payload) : payload,
        encoding: Encoding.APPLICATION_JSON,
        target: QueryTarget.BEST_MATCHING,
        consolidation: ConsolidationMode.NONE,
        timeout: Duration.milliseconds.of(this.timeoutMs),
      });
    } catch (e) {
      throw new ClientError("transport", `query ${key}: ${e}`);
    }
    if (!receiver) throw new ClientError("transport", `query ${key}: no receiver`);
    let timedOut = false;
    // A guard in case the bridge never finalises the query (e.g. the WebSocket died).
    let guard: NodeJS.Timeout | undefined;
    const expired = new Promise<"expired">((resolve) => {
      guard = setTimeout(() => resolve("expired"), this.timeoutMs + 2000);
    });
    try {
      for (;;) {
        let reply;
        try {
          reply = await Promise.race([receiver.receive(), expired]);
        } catch {
          break; // the channel closed: the query is final
        }
        if (reply === "expired") { timedOut = true; break; }
        const result = reply.result();
        if (result instanceof Sample) {
          return { ok: true, text: result.payload().toString() };
        }
        if (result instanceof ReplyError) {
          const text = result.payload().toString();
          let parsed: unknown;
          try { parsed = JSON.parse(text); } catch { parsed = undefined; }
          const error = (parsed as { error?: ErrorBody } | undefined)?.error;
          if (error && typeof error.code === "string") return { ok: false, error };
          if (text === "Timeout") { timedOut = true; continue; }
          throw new ClientError("bad_reply", `${key}: error reply that is not allocsvc's: ${text}`);
        }
      }
    } finally {
      clearTimeout(guard);
    }
    if (timedOut || Date.now() - started >= this.timeoutMs) {
      throw new ClientError("timeout", `${key}: no reply within ${(Date.now() - started) / 1000} s`);
    }
    throw new ClientError("no_service", `${key}: no allocsvc instance answered`);
  }

  /** Send a value as JSON; the reply parsed, or a ServiceError for an error reply. */
  async query<R = unknown>(key: string, request: unknown): Promise<R> {
    const answer = await this.queryRaw(key, JSON.stringify(request));
    if (!answer.ok) throw new ServiceError(answer.error);
    try {
      return JSON.parse(answer.text) as R;
    } catch (e) {
      throw new ClientError("bad_reply", `${this.fullKey(key)}: ${e}`);
    }
  }

  solve(request: SolveRequest): Promise<SolveReply> {
    return this.query<SolveReply>("solve", request);
  }

  /** A batch: one item per request, a reply or {error} for that item alone. */
  solveBatch(requests: SolveRequest[]): Promise<(SolveReply | { error: ErrorBody })[]> {
    return this.query("solve", requests);
  }

  decompose(request: DecomposeRequest): Promise<DecomposeReply> {
    return this.query<DecomposeReply>("decompose", request);
  }

  info(): Promise<InfoReply> {
    return this.query<InfoReply>("info", {});
  }

  async close(): Promise<void> {
    await quietly(() => this.session.close());
  }
}
