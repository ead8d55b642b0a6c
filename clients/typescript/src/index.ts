export * from "./types.js";
export { AllocsvcClient, ClientError, ServiceError } from "./client.js";
export type { Answer, ClientErrorCode, ClientOptions } from "./client.js";
