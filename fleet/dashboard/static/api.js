// The fleet API as the dashboard calls it: every request sends the analyst
// token kept in sessionStorage; failures become ApiError with a message that
// says what to do (which scope is needed, how to create a token).

const TOKEN_KEY = "motoprofile.fleet.token";

/** The /v1 API next to this page (/dashboard/ -> /v1/), prefix-safe behind a proxy. */
export const API_BASE = new URL("../v1/", document.baseURI);

/** The service's base URL, as replay's --fleet option wants it (no trailing slash). */
export const SERVICE_URL = new URL("../", document.baseURI).href.replace(/\/$/, "");

export const CREATE_TOKEN = "motoprofile fleet token create --scope analyst";

export function getToken() {
  return sessionStorage.getItem(TOKEN_KEY) || "";
}

export function setToken(token) {
  sessionStorage.setItem(TOKEN_KEY, token);
}

export function clearToken() {
  sessionStorage.removeItem(TOKEN_KEY);
}

/** An answer other than 2xx, or no answer: `auth` is true for 401/403. */
export class ApiError extends Error {
  constructor(status, code, message) {
    super(message);
    this.status = status;
    this.code = code;
    this.auth = status === 401 || status === 403;
  }
}

function explain(status, code, serverMessage) {
  const said = serverMessage ? ` (${status}: ${serverMessage})` : ` (${status})`;
  if (status === 401) {
    return `The service did not accept this token${said}. The dashboard needs a token ` +
      `with the analyst scope: create one on the server with "${CREATE_TOKEN}" and ` +
      "enter it above.";
  }
  if (status === 403) {
    return `This token may not read fleet data${said}. The dashboard needs the analyst ` +
      `scope (admin works too): create an analyst token with "${CREATE_TOKEN}" and ` +
      "enter it above.";
  }
  if (status === 429) {
    return `Too many requests with this token${said}; wait a few seconds and try again.`;
  }
  return `The service answered ${status} ${code || ""}${serverMessage ? ": " + serverMessage : ""}`;
}

async function request(path, params) {
  const token = getToken();
  if (!token) {
    throw new ApiError(401, "no_token", explain(401, "no_token", "no token entered"));
  }
  const url = new URL(path, API_BASE);
  if (params) url.search = params.toString();
  let response;
  try {
    response = await fetch(url, {
      headers: { Authorization: `Bearer ${token}`, Accept: "application/json" },
      cache: "no-store",
      credentials: "omit",
    });
  } catch (err) {
    throw new ApiError(0, "network",
      `The fleet service did not answer (${err.message}); is it running?`);
  }
  if (!response.ok) {
    let code = "";
    let message = "";
    try {
      const body = await response.json();
      code = body.error || "";
      message = body.message || "";
    } catch {
      message = response.statusText;
    }
    throw new ApiError(response.status, code, explain(response.status, code, message));
  }
  return response;
}

/** GET `path` (relative to /v1/) with URLSearchParams `params`; the parsed JSON. */
export async function getJson(path, params) {
  const response = await request(path, params);
  return response.json();
}

/** GET `path` as a Blob (for downloads). */
export async function getBlob(path) {
  const response = await request(path);
  return response.blob();
}

/** A path segment: vehicle ids may hold any character but NUL. */
export function seg(text) {
  return encodeURIComponent(text);
}
