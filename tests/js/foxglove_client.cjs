// Foxglove's own code against the live view: its WebSocket protocol client
// (@foxglove/ws-protocol, what the Foxglove app speaks), its ros2msg schema parser
// (@foxglove/rosmsg) and its CDR message reader (@foxglove/rosmsg2-serialization), which the
// app uses to decode ROS 2 channels.
//
//     node foxglove_client.cjs URL SECONDS
//
// Subscribes to every advertised channel, parses every schema and decodes every message for
// SECONDS, then prints one JSON line: {"server": name, "channels": {topic: {"schema": name,
// "parsed": bool, "error"?}}, "decoded": {topic: n}, "errors": {topic: first error},
// "tip_command": [[receive ns, stamp ns, x, y, z], ...], "images": {topic: [[receive ns,
// format, bytes, first two bytes], ...]}}.

"use strict";
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const { parse } = require("@foxglove/rosmsg");
const { MessageReader } = require("@foxglove/rosmsg2-serialization");
const WebSocket = require("ws");

const [url, seconds] = [process.argv[2], Number(process.argv[3])];
const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const out = { server: null, channels: {}, decoded: {}, errors: {}, tip_command: [], images: {} };
const subscriptions = new Map();

const nanos = (t) => BigInt(t.sec) * 1000000000n + BigInt(t.nanosec);

client.on("serverInfo", (info) => {
  out.server = info.name;
});
client.on("advertise", (channels) => {
  for (const c of channels) {
    const entry = { schema: c.schemaName, parsed: false };
    out.channels[c.topic] = entry;
    if (c.encoding !== "cdr" || c.schemaEncoding !== "ros2msg") {
      entry.error = `encoding ${c.encoding}, schema encoding ${c.schemaEncoding}`;
      continue;
    }
    let reader;
    try {
      reader = new MessageReader(parse(c.schema, { ros2: true }));
      entry.parsed = true;
    } catch (e) {
      entry.error = String(e);
      continue;
    }
    subscriptions.set(client.subscribe(c.id), { topic: c.topic, reader });
    out.decoded[c.topic] = 0;
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const s = subscriptions.get(subscriptionId);
  if (!s) return;
  let msg;
  try {
    msg = s.reader.readMessage(data);
  } catch (e) {
    out.errors[s.topic] ??= String(e);
    return;
  }
  out.decoded[s.topic] += 1;
  if (s.topic === "/ctr/tip_command") {
    const p = msg.point;
    out.tip_command.push([String(timestamp), String(nanos(msg.header.stamp)), p.x, p.y, p.z]);
  } else if (s.topic.endsWith("/image/compressed")) {
    (out.images[s.topic] ??= []).push([
      String(timestamp),
      msg.format,
      msg.data.length,
      [msg.data[0], msg.data[1]],
    ]);
  }
});
client.on("error", (e) => {
  out.errors["(connection)"] ??= String(e && e.message ? e.message : e);
});
setTimeout(() => {
  client.close();
  process.stdout.write(JSON.stringify(out) + "\n");
  process.exit(0);
}, seconds * 1000);
