// allocsvc over zenoh-ts: a WebSocket to zenohd's remote-api plugin, which queries the service.
//
// Like the Rust client: target BEST_MATCHING (the service's queryables are complete, so each
// query goes to one instance), consolidation NONE (the first reply is handed over as soon as it
// arrives), first reply wins; a timeout or a missing service is retried (operations are pure),
// an error reply from the service, an invalid key and a request that cannot be encoded are final.
//
// No global side effects: the client never touches console.* or any other global. (zenoh-ts
// itself logs its connection with console.log / console.warn; an application that minds can
// filter those in its own logger.)

import {
  Config, ConsolidationMode, Duration, Encoding, KeyExpr, QueryTarget, ReplyError, Sample, Session, open,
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

/**
 * The client's own error codes: no answer (`timeout`, `no_service`, `transport`), a reply that is
 * not the contract's (`bad_reply`), a bad argument (`invalid_argument`: a key that is not a key
 * expression, an option out of range), or a request that does not encode as JSON
 * (`invalid_request`, as the service would call it; never sent).
 */
export type ClientErrorCode =
  | "timeout" | "no_service" | "transport" | "bad_reply" | "invalid_argument" | "invalid_request";

/** A query that got no answer from the service; `code` says why. */
export class ClientError extends Error {
  override readonly name = "ClientError";
  constructor(readonly code: ClientErrorCode, readonly detail: string) {
    super(`${code}: ${detail}`);
  }
  /** `{"error": {"code", "message"}}`, the shape of the service's error replies. */
  toJSON(): { error: ErrorBody } {
    return { error: { code: this.code, message: this.detail } };
  }
}

/** The service's error reply (invalid_json, invalid_request, ...); `error.path` names the field. */
export class ServiceError extends Error {
  override readonly name = "ServiceError";
  constructor(readonly error: ErrorBody) {
    super(`${error.code}${error.path ? ` at ${error.path}` : ""}: ${error.message}`);
  }
}

/** The outcome of a query that reached the service. */
export type Answer = { ok: true; text: string } | { ok: false; error: ErrorBody };

const sleep = (ms: number) => new Promise((resolve) => setTimeout(resolve, ms));

/** Zenoh's text without the Rust source location it appends (" at /…rs:N."). */
function zenohText(error: unknown): string {
  return String(error).replace(/ at \/\S*\.rs:\d+\.?/g, "").replace(/\s+/g, " ").trim();
}

/** `key` checked as a Zenoh key expression; ClientError("invalid_argument") naming the rule. */
function checkKey(key: string): void {
  try {
    new KeyExpr(key);
  } catch (e) {
    const text = zenohText(e);
    const rule = text.includes("`: ") ? text.slice(text.indexOf("`: ") + 3) : text;
    throw new ClientError("invalid_argument", `invalid key expression ${JSON.stringify(key)}: ${rule}`);
  }
}

/** The request as JSON text, or ClientError("invalid_request") if it does not encode. */
function encode(request: unknown): string {
  try {
    const text = JSON.stringify(request);
    if (text === undefined) throw new TypeError(`${typeof request} is not JSON`);
    return text;
  } catch (e) {
    throw new ClientError("invalid_request", `the request does not encode as JSON: ${e instanceof Error ? e.message : e}`);
  }
}

const nonNegative = (name: string, value: number | undefined, fallback: number): number => {
  const v = value ?? fallback;
  if (!Number.isFinite(v) || v < 0) throw new ClientError("invalid_argument", `${name} must be a finite number >= 0, got ${v}`);
  return v;
};

/** A session to allocsvc through zenohd's remote-api plugin. */
export class AllocsvcClient {
  private constructor(
    private readonly session: Session,
    readonly prefix: string,
    readonly timeoutMs: number,
    readonly retries: number,
    readonly backoffMs: number,
  ) {}

  /** Connect to the remote-api WebSocket of a zenohd in front of the service. */
  static async open(options: ClientOptions): Promise<AllocsvcClient> {
    if (typeof WebSocket === "undefined") {
      throw new ClientError("transport", "no global WebSocket: run node with --experimental-websocket (Node 20) or Node >= 22");
    }
    if (!/^wss?\/[^/:]+:\d+$|^wss?\/\[[^\]]+\]:\d+$/.test(options.locator)) {
      throw new ClientError("invalid_argument", `locator ${JSON.stringify(options.locator)}: expected ws/<host>:<port>, e.g. ws/127.0.0.1:10000`);
    }
    const prefix = (options.prefix ?? "allocsvc").replace(/^\/+|\/+$/g, "");
    checkKey(prefix);
    const timeoutMs = nonNegative("timeoutMs", options.timeoutMs, 10000);
    const retries = Math.floor(nonNegative("retries", options.retries, 2));
    const backoffMs = nonNegative("backoffMs", options.backoffMs, 100);
    let session: Session;
    try {
      session = await open(new Config(options.locator));
    } catch (e) {
      throw new ClientError("transport", `cannot open ${options.locator}: ${zenohText(e)}`);
    }
    return new AllocsvcClient(session, prefix, timeoutMs, retries, backoffMs);
  }

  /** `<prefix>/<key>`, or `key` itself when it holds a "/". */
  fullKey(key: string): string {
    return key.includes("/") ? key : `${this.prefix}/${key}`;
  }

  /**
   * Send `payload` (JSON text, sent as is) with retries; throws ClientError when no answer:
   * at once, without sending, for a key that is not a key expression.
   */
  async queryRaw(key: string, payload: string | Uint8Array): Promise<Answer> {
    const full = this.fullKey(key);
    checkKey(full);
    for (let attempt = 0; ; attempt++) {
      try {
        return await this.attempt(full, payload);
      } catch (e) {
        const retryable = e instanceof ClientError && ["timeout", "no_service", "transport"].includes(e.code);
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
      throw new ClientError("transport", `query ${key}: ${zenohText(e)}`);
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
    const answer = await this.queryRaw(key, encode(request));
    if (!answer.ok) throw new ServiceError(answer.error);
    try {
      return JSON.parse(answer.text) as R;
    } catch (e) {
      throw new ClientError("bad_reply", `${this.fullKey(key)}: ${e}`);
    }
  }

  /** The optimal force distribution of one problem. */
  solve(request: SolveRequest): Promise<SolveReply> {
    return this.query<SolveReply>("solve", request);
  }

  /** A batch: one item per request, a reply or {error} for that item alone. */
  solveBatch(requests: SolveRequest[]): Promise<(SolveReply | { error: ErrorBody })[]> {
    return this.query("solve", requests);
  }

  /** The co-/counter-active split of measured wrenches. */
  decompose(request: DecomposeRequest): Promise<DecomposeReply> {
    return this.query<DecomposeReply>("decompose", request);
  }

  /** Version, keys, solvers and limits of the instance that answers. */
  info(): Promise<InfoReply> {
    return this.query<InfoReply>("info", {});
  }

  /** End the session. */
  async close(): Promise<void> {
    await this.session.close();
  }
}
