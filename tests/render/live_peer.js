// Clients of rpr3's live view as they behave in the wild, for the tests of a server no client
// can stall (tests/python/test_live.py): each an npm @foxglove/ws-protocol FoxgloveClient over
// its own `ws` connection (subprotocol foxglove.sdk.v1), subscribed to every channel advertised,
// counting what arrives. All of them in this one process, so that they connect together.
//
//   node live_peer.js ws://127.0.0.1:PORT OUT.json MODE[,MODE...] [--leave-after S]
//                     [--stall-for S] [--timeout S]
//
//   read   reads everything until the server closes the connection;
//   stall  subscribes, then stops reading — the socket paused, the TCP connection kept open, as
//          a backgrounded browser tab — for --stall-for seconds (default: until --timeout), then
//          reads again (what the kernel kept, then the close if the server closed);
//   leave  reads, then closes its end --leave-after seconds (default 1) after its first message.
//
// It prints "subscribed" once every client has sent its subscriptions, and when every client is
// done (closed, or --timeout, default 120 s) writes a list, one report per client:
//   {"mode", "counts": {topic: n}, "first": {topic: ns}, "last": {topic: ns}, "times",
//    "closedBy": "server"|"self"|"timeout", "subscribedAt", "closedAt"}
// (ns as decimal strings; subscribedAt, closedAt: ms since the start) to OUT.json.
"use strict";

const fs = require("fs");
const WebSocket = require("ws");
const { FoxgloveClient } = require("@foxglove/ws-protocol");

const [url, outFile, modes] = process.argv.slice(2);
function option(name, fallback) {
  const i = process.argv.indexOf(name);
  return i > 0 ? Number(process.argv[i + 1]) : fallback;
}
const timeoutS = option("--timeout", 120);
const leaveAfterS = option("--leave-after", 1);
const stallForS = option("--stall-for", timeoutS);
const t0 = Date.now();
const reports = [];
let pending = 0;
let unsubscribed = 0;

function finished() {
  pending -= 1;
  if (pending === 0) {
    fs.writeFileSync(outFile, JSON.stringify(reports));
    process.exit(0);
  }
}

function peer(mode) {
  const out = {
    mode, counts: {}, first: {}, last: {}, times: 0, closedBy: null, subscribedAt: null,
    closedAt: null,
  };
  reports.push(out);
  pending += 1;
  unsubscribed += 1;
  const ws = new WebSocket(url, ["foxglove.sdk.v1"]);
  const client = new FoxgloveClient({ ws });
  const bySubscription = new Map();
  let done = false;
  const finish = (by) => {
    if (done) return;
    done = true;
    out.closedBy = by;
    out.closedAt = Date.now() - t0;
    finished();
  };
  client.on("advertise", (list) => {
    for (const ch of list) bySubscription.set(client.subscribe(ch.id), ch.topic);
    if (out.subscribedAt === null) {
      out.subscribedAt = Date.now() - t0;
      unsubscribed -= 1;
      if (unsubscribed === 0) process.stdout.write("subscribed\n");
    }
    if (mode === "stall") {
      // Stop reading: nothing more is taken from the socket, which stays open.
      setImmediate(() => ws._socket.pause());
      setTimeout(() => ws._socket.resume(), stallForS * 1000);
    }
  });
  let leaving = null;
  client.on("message", ({ subscriptionId, timestamp }) => {
    const topic = bySubscription.get(subscriptionId);
    out.counts[topic] = (out.counts[topic] || 0) + 1;
    const ns = timestamp.toString();
    if (!(topic in out.first)) out.first[topic] = ns;
    out.last[topic] = ns;
    if (mode === "leave" && leaving === null) {
      leaving = setTimeout(() => {
        ws.close();
        finish("self");
      }, leaveAfterS * 1000);
    }
  });
  client.on("time", () => {
    out.times += 1;
  });
  client.on("error", () => {});
  client.on("close", () => finish("server"));
  setTimeout(() => finish("timeout"), timeoutS * 1000);
}

for (const mode of modes.split(",")) peer(mode);
