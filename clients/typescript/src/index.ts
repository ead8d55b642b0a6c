export * from "./types.js";
export { AllocsvcClient, ClientError, ServiceError } from "./client.js";
export type { Answer, ClientOptions } from "./client.js";
export { loadCases, matches, check, runVectors, summaryLine } from "./vectors.js";
export type { Case, Summary } from "./vectors.js";
