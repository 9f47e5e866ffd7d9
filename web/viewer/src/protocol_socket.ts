// The viewer's one connection: FlatBuffers requests over the gateway's WebSocket, replies matched
// to requests by id, each call's round trip timed.
import * as flatbuffers from 'flatbuffers';
import { Request } from './gen/posetree/protocol/request';
import { RequestBody } from './gen/posetree/protocol/request-body';
import { Response } from './gen/posetree/protocol/response';
import { StatusCode } from './gen/posetree/protocol/status-code';

export class DaemonError extends Error {
  constructor(readonly status: string, message: string) {
    super(`${status}: ${message}`);
  }
}

export interface Reply {
  response: Response;
  ms: number;  // from send to the reply's arrival
}

interface Pending {
  resolve: (r: Reply) => void;
  reject: (e: Error) => void;
  sent: number;
  what: string;
}

// The socket index.html opened before this script loaded (the handshake overlaps the loading),
// once, while it is still connecting or open.
function adoptEarly(url: string): WebSocket | null {
  const w = window as unknown as { posetreeEarlySocket?: WebSocket };
  const ws = w.posetreeEarlySocket;
  delete w.posetreeEarlySocket;
  return ws && ws.url === url && ws.readyState <= WebSocket.OPEN ? ws : null;
}

// The longest a request waits before the page says so (the gateway's own wait is 30 s).
const kTimeoutMs = 35000;

export class ProtocolSocket {
  private ws: WebSocket | null = null;
  private nextId = 1;
  private pending = new Map<bigint, Pending>();
  private opened: Promise<void> | null = null;
  maxMessageBytes = 4 << 20;  // the daemon's, once Info has told it
  onTrouble: (text: string) => void = () => {};

  constructor(private url: string) {}

  private open(): Promise<void> {
    if (this.opened) return this.opened;
    this.opened = new Promise((resolve, reject) => {
      const ws = adoptEarly(this.url) ?? new WebSocket(this.url);
      ws.binaryType = 'arraybuffer';
      if (ws.readyState === WebSocket.OPEN) resolve();
      ws.onopen = () => resolve();
      ws.onerror = () => reject(new Error(`cannot reach the gateway at ${this.url}`));
      ws.onmessage = (e) => this.receive(new Uint8Array(e.data as ArrayBuffer));
      ws.onclose = (e) => {
        const why = `the gateway closed the connection (code ${e.code}${e.code === 1009 ? ', message too big' : ''}${e.reason ? ': ' + e.reason : ''})`;
        this.failAll(why);
        this.ws = null;
        this.opened = null;
        this.onTrouble(why);
      };
      this.ws = ws;
    });
    return this.opened;
  }

  private failAll(why: string) {
    for (const p of this.pending.values()) p.reject(new Error(`${p.what}: ${why}`));
    this.pending.clear();
  }

  private receive(bytes: Uint8Array) {
    const bb = new flatbuffers.ByteBuffer(bytes);
    if (bytes.length < 8 || !bb.__has_identifier('PTR1')) {
      this.onTrouble(`a reply of ${bytes.length} bytes that is not a posetree response`);
      return;
    }
    const response = Response.getRootAsResponse(bb);
    const id = response.id();
    const p = this.pending.get(id);
    if (!p) {
      // Id 0 answers a frame the gateway or daemon could not read: no request to give it to.
      const status = StatusCode[response.status()] ?? String(response.status());
      this.onTrouble(`${status}: ${response.message() ?? ''}`);
      return;
    }
    this.pending.delete(id);
    if (response.status() !== StatusCode.Ok) {
      p.reject(new DaemonError(StatusCode[response.status()] ?? String(response.status()),
                               response.message() ?? ''));
      return;
    }
    p.resolve({ response, ms: performance.now() - p.sent });
  }

  // Builds a request around the body `build` writes and waits for its reply.
  async call(what: string, type: RequestBody,
             build: (b: flatbuffers.Builder) => flatbuffers.Offset): Promise<Reply> {
    await this.open();
    const b = new flatbuffers.Builder(1024);
    const body = build(b);
    const id = BigInt(this.nextId++);
    Request.startRequest(b);
    Request.addId(b, id);
    Request.addVersion(b, 1);
    Request.addBodyType(b, type);
    Request.addBody(b, body);
    Request.addTimeoutMs(b, 30000);
    b.finish(Request.endRequest(b), 'PTQ1');
    return this.sendBytes(what, b.asUint8Array(), id);
  }

  // Sends finished bytes (a test sends malformed ones this way) and waits for reply `id`.
  async sendBytes(what: string, bytes: Uint8Array, id: bigint): Promise<Reply> {
    await this.open();
    if (bytes.length > this.maxMessageBytes)
      throw new Error(`${what}: the request is ${bytes.length} bytes, above the daemon's ` +
                      `limit of ${this.maxMessageBytes}`);
    return new Promise((resolve, reject) => {
      const sent = performance.now();
      this.pending.set(id, { resolve, reject, sent, what });
      this.ws!.send(bytes);
      setTimeout(() => {
        if (this.pending.delete(id))
          reject(new Error(`${what}: no reply within ${kTimeoutMs / 1000} s`));
      }, kTimeoutMs);
    });
  }
}
