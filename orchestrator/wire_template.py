"""The prose of WIRE.md: what each primitive state means, and the document's template.

The template's ``{fields}`` are filled by :mod:`orchestrator.wire` from the code (keys, topic
table, codec, zenoh configuration, sim settings), so the values it quotes cannot drift.
"""

#: What each primitive state tells a brain (export refuses a state missing here).
STATE_MEANINGS: dict[str, str] = {
    "queued": "accepted, but the experimenter holds the robot (gate); `running` follows on its "
    "release, or `refused` with a reason starting `cancelled:`",
    "running": "accepted and started; frames and proprioception of this command follow",
    "done": "the primitive ended; the robot waits for the next command",
    "refused": "not executed (`reason` says why), and nothing else changes: a robot that waited "
    "still waits for a command, and a primitive that was running runs on to its own status (a "
    "command the body could run is then refused as `busy: …`)",
    "timeout": "stopped: it ran past the primitive limit, or ends a safe stop held for a silent "
    "brain (`primitive` is `stop`); the robot waits for the next command",
    "fallen": "the body fell during the primitive; the robot waits for the next command",
}

TEMPLATE = """# The visuomotor wire format

How a client in any language talks to the visuomotor bus, with no access to its Python code.
This folder holds this file and one JSON Schema per message (`<Model>.schema.json`, JSON
Schema 2020-12). The sections below are: connecting, encoding, keys, the lockstep, liveness,
the robot description, and a sim for one brain, then a minimal brain.

## 1. Connecting

The bus is **zenoh** ({zenoh}). One zenoh **router** listens on loopback at
`{endpoint}`; every service is a zenoh **client** of it, with multicast and gossip scouting
off, so nothing leaves the machine. The environment variable `{endpoint_env}` moves the
endpoint (e.g. `tcp/127.0.0.1:7500`), for the router and every service alike.

- `visuomotor up` starts the router with the whole process graph;
  `visuomotor router` (or `python -m services.runtime.router`) starts the router alone;
  `visuomotor router --config FILE` (or `VM_ZENOH_ROUTER_CONFIG`) opens a router's JSON5 file
  instead. A service refuses a router's file and the router a client's.
- The configuration a client opens (JSON5; replace the endpoint when `{endpoint_env}` is set):

```json5
{client_json5}
```

- `timeout_ms: {connect_timeout}` makes opening the session wait for the router as long as it
  takes: while no router listens on the endpoint, `open` blocks, for ever if none comes. A
  client that must give up sets a positive number of milliseconds instead; `open` then fails
  with an error after that time (zenoh: "Unable to connect to any of [...]").

- Across machines, the Python services read a zenoh JSON5 file named by `{config_env}` (or
  `--zenoh-config FILE`); `compose/zenoh/` holds ready ones ({compose_files}): a router that
  listens on the LAN, over TCP or mutual TLS, and the matching clients (the same settings as
  above, with the router's address as `connect` endpoint, and the TLS certificates under
  `transport`). A foreign client on another machine opens the same configuration.

Publishers put with congestion control **block** (never drop) and default reliability. The
zenoh payload is the msgpack bytes alone: no zenoh encoding or attachment is set or read. A
sample's key is concrete (no wildcard) and names the robot or service it concerns.

## 2. Encoding

Every payload is one **msgpack map** holding the fields of the message's pydantic model, named
and typed as in its JSON Schema:

- Map keys are msgpack strings; strings are UTF-8 msgpack `str`; integers are msgpack ints; a
  `number` field takes a msgpack float (64-bit) or int; `null` is msgpack nil; a nested object
  (`$defs` in the schema) is a msgpack map; a list or tuple is a msgpack array.
- A field with a `default` may be left out; every `required` field must be present. Unknown
  fields are refused (`additionalProperties: false`), as is any value outside the schema's
  bounds, pattern, `enum` or `const`.
- **Envelope**: every message carries `schema_version` (int, `const` in its schema; 1 for every
  message here), `seq` (int ≥ 0, counts messages per publisher and key; no receiver
  refuses a message for its `seq`, so a gap is fine) and `stamp_s` (float ≥
  0, **sim time** in seconds, never the wall clock). A Python publisher fills the two when they
  are left unset: `seq` 0 becomes its next count on that key (1, 2, …) and `stamp_s` 0.0 the
  sim time of the newest message it handled, so an output carries the time of the input that
  caused it. A foreign publisher does the same itself: `seq` from 1 upward per key, `stamp_s`
  copied from the message it answers.
- **NaN**: every scalar float must be finite; a msgpack NaN or infinity in one refuses the whole
  message. Arrays are finite unless the table below allows NaN (it marks a missing value) or
  ±inf. A JSON Schema `number` admits NaN, so a validator does not catch it: the sender must.
- A payload larger than {max_payload}, one that is not a msgpack map, or one that does not
  validate is dropped by its receiver, counted in its health (`dropped_invalid`,
  `dropped_by_key`) and logged once per key and reason. Nothing answers it, except that the
  sim answers a command whose `seq` it can read (section 4, step 2).

### Arrays

A numpy array is a msgpack map with exactly three keys:

- `dtype`: a numpy type string, one of {dtypes} (the first character is the byte order:
  `<` little-endian, `|` single byte; `b1` bool, `u1`/`u2` unsigned, `i2`/`i4`/`i8` signed,
  `f4`/`f8` IEEE floats; the number is the size in bytes);
- `shape`: an array of non-negative ints;
- `data`: a msgpack **bin** of exactly product(shape) × itemsize bytes, **little-endian**,
  **C order** (row-major: the last index varies fastest), so element (i0, …, ik) starts at
  byte itemsize × (…((i0 × shape[1] + i1) × shape[2] + i2)…). At most {max_array} per array.

In numpy: `np.frombuffer(m["data"], m["dtype"]).reshape(m["shape"])`. In a message's JSON
Schema an array field is an `NDArray` object whose `data` is
`{{"type": "string", "contentEncoding": "binary"}}`: that is a msgpack bin, so a JSON Schema
validator checking decoded msgpack must take raw bytes as that string (e.g. a type checker for
which bytes count as `string`). A letter in a shape (`H`, `W`, `N`, `J`, `F`) is one size
across the arrays of one message; a number is a fixed size.

{arrays}

## 3. Keys

Keys are `/`-separated chunks under `{root}/<world>/`; a chunk matches `{chunk}` (a world,
robot or service name), and in a pattern `*` stands for one chunk, `**` for any number.
`<world>` is the world a sim runs (`--world`, e.g. `sketch`), `<robot>` a robot of it (its
description's `robot`), `<service>` a service name. A brain is one of {brains};
`orchestrator` is the experimenter (probes and recorders included).
Everything under `{root}/<world>/referee/` is ground truth that no brain may read.

{key_table}

A queryable answers a zenoh `get` on its key with one reply whose payload is one message of
its model (the reply's key is the queryable's own). Message schemas:

{models}

## 4. The lockstep

Time belongs to the sim, and it advances in lockstep with the brains:

1. A robot **waits** from start-up until its brain's first command, and again from the end of
   each primitive until the next command. The sim advances **only while every robot has a
   primitive running**; while one waits the whole world stands still, however long its brain
   takes. So nothing (frames, proprioception, clock) is published for a robot before its first
   command.
2. A brain sends a `PrimitiveCommand` on `{cmd}`: `robot` equal to the key's robot,
   `primitive` the `name` of one of the description's primitives, `params` a map with exactly
   that primitive's parameters, each finite and within `[min, max]`, and its own `seq` (unique
   per robot: from 1 upward). The command's `seq` is its id: the sim only echoes it, never
   checks its order, so it may skip (1, 2, 10 is fine); a seq used twice makes two commands'
   answers alike. A command that fits its schema but not the body is `refused`. One that does
   not fit its schema (a NaN or infinite parameter, a field missing, unknown or out of bounds)
   is dropped and counted (section 2), and when its payload is a msgpack map whose `seq` is an
   int ≥ 0 (or left out: 0) the sim answers it too: a `refused` status of that `command_seq`
   for the key's robot, `primitive` as sent (when it is a string), `reason` `invalid: ` and the
   first problem. A NaN `stride`, for instance, is answered with the reason
   `{invalid_example}`.
   A payload with no such `seq` gets no answer.
3. The sim answers on `{status}` with `PrimitiveStatus` messages whose `command_seq` is the
   command's `seq` (and `primitive` its primitive). Their `state` goes `running` → `done` (or
   `timeout`, `fallen`); `refused` instead of `running` when the command cannot run; `queued`
   before `running` only while the experimenter gates the robot. The states:

{states}

4. While a command runs, `CameraImage` frames (`{camera}`, one per camera `period_s` of sim
   time, the first one period after the start) and `Proprioception` (`{proprio}`, one per
   proprioception period of the body, the first one period after the start; the description
   does not give the period: {proprio_periods}) carry its seq as
   `command_seq`. When it ends, the sim sends the primitive's last frame
   (`last_of_command: true`), then its proprioception, then the status that ends it, in that
   order on the link: a client that handles samples in arrival order across keys (one
   callback thread) has the last frame before the status. A frame with `placed: true` follows
   a jump of the view (the robot was placed or the world reset).
5. A brain **answers each status that ends a command** (`done`, `timeout`, `fallen`, or
   `refused` other than `busy:`) with its next `PrimitiveCommand`, deciding on that command's
   last frame. A command sent while another runs is refused (`busy: …`) and changes nothing.
6. A brain that is **gone** does not stall the world. A robot is *unattended* while a token
   of one of its brains (section 5) is gone and has not come back, or when it never had a
   token. An unattended robot that waits (step 1) for {silent} s of wall time ({startup} s
   while it has run no command), counted from the later of the moment it began to wait and
   the moment a token of it last went away, gets a **safe stop**:
   - it begins with no status: the body's primitive stops, and the robot counts as running
     for {hold} s of sim time, so the world goes on;
   - meanwhile frames and proprioception come on the same schedule as for a command, carrying
     the `command_seq` of the robot's last command that **ran** (a command that was refused,
     or queued and cancelled, does not count; 0 when none ran);
   - at its end come a second frame with `last_of_command: true` for that seq, its
     proprioception, then a `timeout` status with `primitive` `stop` and that `command_seq`:
     that command's statuses read `running`, `done` (or how it ended), then `timeout`;
   - then the robot waits again, and while it stays unattended each further {silent} s of
     waiting ({startup} s if it has run no command) brings another safe stop;
   - a command that comes during the hold starts at once: the hold ends with no status of its
     own, and the command's `running` follows.

   A live brain is waited for however long it takes; a brain that declares no token at all
   is unattended, so every wait of its robot past {silent} s ends in a safe stop. A primitive
   running past {max_primitive} s of sim time ends with `timeout`. (These are the sim's
   defaults: `--silent-timeout-s`, `--startup-timeout-s`, `--hold-s`, `--max-primitive-s`.)

The experimenter's gate (`SimFixture` actions `gate_robot`, `release_robot`, `ungate_robot`
on the `fixture` key) concerns only an experimenter; a brain sees at most a `queued` status
before `running`, or a queued command `refused` as `cancelled: …`.

## 5. Liveness

A service declares a zenoh **liveliness token** on `{alive}` (e.g. a brain `qlearner` of
robot `mobile`), **after** declaring its subscriptions, so that nothing it needs is missed
once it is seen. A foreign brain's `<service>` is a name of its own (a key chunk, e.g.
`mybrain`): any but `sim`, and none that another service of the same robot runs under. On a
secure router (mutual TLS with access control, `compose/zenoh/*-tls.json5`) only the
identities {cmd_identities} may put a robot's `cmd`, each with its certificate
(`<service>-<robot>`) and only its own token: there a foreign brain runs as one of them and
declares that service's name. The token is how:

- the sim knows a robot's brain is alive, and waits for its commands as long as it takes
  (section 4): every token `{root}/<world>/alive/<service>/<robot>` whose `<service>` is not
  `sim` is a brain of that robot;
- the compose readiness probes (`python -m orchestrator.probe alive <service> <robot> --world
  <world>`, a liveliness `get` on the key) see a service as started;
- the experimenter waits for the graph before a run.

Every token of a robot counts: one going away leaves the robot unattended (section 4, step
6), even while others stay. The sim's own token is `{sim_alive}`. Undeclare the token (or
close the session) on exit.

Every Python service (the sim as `sim`/`all`) answers the queryable `{health}` with its
`ServiceHealth` counters (`visuomotor health` lists them); a foreign client may answer it too,
with its own counters.

## 6. The robot description

A brain knows its body only through the bus: it sends a zenoh `get` on `{description}` and
takes the one reply's payload as a `RobotDescription`: `robot`, `spec_name`, `body_kind`
(`humanoid` or `mobile`), `joint_count`, `height_m`, `camera` (`width_px`, `height_px`,
`lens_id`, `fov_deg`, `period_s`, `pitch_rad`, `eye_height_m`) and `primitives` (each a `name`,
its `module`, a `meaning`, and `params`: each a `name`, `min`, `max`, `unit`, `meaning`).
The robot's frames are `height_px` × `width_px` × 3 `|u1` RGB. Until the sim is up the `get`
has no reply: ask again (e.g. every 0.2 s with a 1 s timeout). `<robot>` = `*` gets every
robot of the world, one reply each.

## 7. A sim for one brain

A sim serves every robot of its layout (`--layout`: a name in `sim/worlds/` or a TOML file;
{default_layout} when not given) and advances only while every one of them runs (section 4).
A brain of one robot therefore needs a sim with that robot alone. On the default layout, which
has two humanoids, a lone brain's world moves {hold} s of sim time (the other robot's safe
stop) per {startup} s of wall time. The layouts and their robots (`robot (spec)`):

{layouts}

`--robots SPEC` (a robot named after its spec) or `--robots NAME=SPEC`, repeatable, replaces
the layout's robots; a spec is one of {specs} or a TOML path. A robot named in the layout keeps
its place there; another is lined up at x = 0. With the router up (section 1), on the same
endpoint (`mine` is any world name; the brain's keys use it):

```sh
{one_robot_commands}
```

## A minimal brain

1. Open a client session (section 1), with a sim for its robot (section 7).
2. Query `{description}` until it answers; pick the primitives it offers.
3. Subscribe to `{status}` (and `{camera}` if it looks), in one callback thread.
4. Declare the token `{alive}` with `<service>` its name (section 5).
5. Send a `PrimitiveCommand` (seq 1); on each status that ends the command in flight, send the
   next one (seq + 1), stamped with that status's `stamp_s`.
"""
