#!/usr/bin/python3
"""A test frontend that plays Cura's part towards the released CuraEngine.

It evaluates Cura's setting definitions into the full Slice message (global and per-extruder
settings, `value`/`resolve`/`limit_to_extruder` expressions evaluated over the other settings),
optionally starts maam-plugin as Cura starts a backend plugin and registers it for the postprocess
slot, starts `CuraEngine connect`, sends the mesh, collects the engine's messages and writes the
G-code file the way Cura's frontend assembles it (prefix on top, layers in arrival order,
post-slice tokens replaced, the settings block at the end).

Runs on Debian's python3-arcus (module `Arcus`), which loads Cura.proto at run time.
"""

import argparse
import ast
import json
import math
import os
import re
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time

POSTPROCESS_MODIFY_SLOT = 101


class FrontendError(Exception):
    """Bad input; the message names the file or field. Exit status 2."""


class RunFailure(FrontendError):
    """The engine or the plugin failed before a slice could run. Exit status 1."""


# --------------------------------------------------------------------------------------------
# Setting definitions and their evaluation
# --------------------------------------------------------------------------------------------

def _walk(tree, out, source):
    for key, d in tree.items():
        if not isinstance(d, dict) or "type" not in d:
            raise FrontendError(f"{source}: setting '{key}' has no type")
        out[key] = d
        _walk(d.get("children", {}), out, source)


def load_definition(path):
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        raise FrontendError(f"{path}: {e}") from e
    if not isinstance(data.get("settings"), dict):
        raise FrontendError(f"{path}: no 'settings' object")
    out = {}
    _walk(data["settings"], out, path)
    return out


def plugin_definitions(package_dir):
    """The package's settings renamed as Cura renames the settings a backend plugin adds."""
    plugin_json = os.path.join(package_dir, "plugin.json")
    try:
        with open(plugin_json, encoding="utf-8") as f:
            meta = json.load(f)
        plugin_id, version = meta["id"], meta["version"]
    except (OSError, json.JSONDecodeError, KeyError) as e:
        raise FrontendError(f"{plugin_json}: {e}") from e
    prefix = f"_plugin__{plugin_id.lower()}__{version.replace('.', '_')}__"
    defs = {}
    for name in sorted(os.listdir(package_dir)):
        if name.endswith(".def.json"):
            path = os.path.join(package_dir, name)
            try:
                with open(path, encoding="utf-8") as f:
                    tree = json.load(f)
            except (OSError, json.JSONDecodeError) as e:
                raise FrontendError(f"{path}: {e}") from e
            flat = {}
            _walk(tree, flat, path)
            for key, d in flat.items():
                defs[prefix + key] = d
    return plugin_id, version, prefix, defs


class Stacks:
    """Cura's global stack and one extruder stack, reduced to what the Slice message needs.

    Lookup order as in Cura: user values, then the extruder definition (extruder stack only),
    then the printer definition; a `value` expression is evaluated in the stack that asked.
    Global settings with a `resolve` expression take it unless the user set them globally;
    `limit_to_extruder` sends a lookup to that extruder.
    """

    CATEGORY = "category"

    def __init__(self, printer, extruder, extra):
        self.printer = dict(printer)
        self.printer.update(extra)
        self.extruder_def = extruder
        self.user_global = {}
        self.user_extruder = {}
        self.extruders = ["0"]
        self._cache = {}
        self._active = set()
        self._resolving = set()
        self._code = {}

    # --- definitions ----------------------------------------------------------------------
    def definition(self, key):
        return self.extruder_def.get(key) or self.printer.get(key)

    def is_setting(self, key):
        d = self.definition(key)
        return d is not None and d["type"] != self.CATEGORY

    def prop(self, key, name, default=None):
        """A definition property; the extruder definition's where it defines the key."""
        for defs in (self.extruder_def, self.printer):
            if key in defs and name in defs[key]:
                return defs[key][name]
        return default

    def per_extruder(self, key):
        # Cura's default for settable_per_extruder is True.
        return bool(self.prop(key, "settable_per_extruder", True))

    def global_keys(self):
        return [k for k, d in self.printer.items() if d["type"] != self.CATEGORY]

    def extruder_keys(self):
        keys = [k for k, d in self.extruder_def.items() if d["type"] != self.CATEGORY]
        keys += [k for k in self.global_keys() if k not in self.extruder_def]
        return keys

    # --- user values ----------------------------------------------------------------------
    def set_user(self, key, text, origin=None):
        origin = origin or f"--setting {key}"
        d = self.definition(key)
        if d is None or d["type"] == self.CATEGORY:
            raise FrontendError(f"{origin}: no such setting in the definitions")
        value = parse_typed(origin, d, text)
        # A profile holds changes only: a value equal to the default is no user setting.
        if "value" not in d and "default_value" in d and value == typed_default(key, d):
            self.user_global.pop(key, None)
            self.user_extruder.pop(key, None)
            self._cache.clear()
            return
        # Cura's settings panel writes per-extruder settings into the active extruder's stack.
        if self.per_extruder(key) and key in self.extruder_keys():
            self.user_extruder[key] = value
        else:
            self.user_global[key] = value
        self._cache.clear()

    # --- evaluation -----------------------------------------------------------------------
    def value(self, key, ctx):
        """The value of `key` in stack `ctx` ("-1" global, "0" the extruder)."""
        memo = (key, ctx, frozenset(self._resolving))
        if memo in self._cache:
            return self._cache[memo]
        if memo in self._active:
            raise FrontendError(f"setting '{key}': its value expression depends on itself")
        self._active.add(memo)
        try:
            result = self._value(key, ctx)
        finally:
            self._active.discard(memo)
        self._cache[memo] = result
        return result

    def _value(self, key, ctx):
        if not self.is_setting(key):
            raise FrontendError(f"no setting '{key}' in the definitions")
        if ctx == "-1":
            # While a key resolves, asking for it again gives its plain value (Cura's
            # _resolving_settings): `max(extruderValues(k))` reaches k's own value this way.
            if self.prop(key, "resolve") is not None and key not in self.user_global and key not in self._resolving:
                self._resolving.add(key)
                try:
                    resolved = self.evaluate(self.prop(key, "resolve"), "-1", f"{key}.resolve")
                finally:
                    self._resolving.discard(key)
                if resolved is not None:
                    return resolved
            limit = self._limit(key, "-1")
            if limit in self.extruders and self.per_extruder(key):
                return self.value(key, limit)
            return self._raw(key, "-1")
        if not self.per_extruder(key):
            return self.value(key, "-1")
        limit = self._limit(key, ctx)
        if limit in self.extruders and limit != ctx:
            return self.value(key, limit)
        return self._raw(key, ctx)

    def _limit(self, key, ctx):
        expr = self.prop(key, "limit_to_extruder")
        if expr is None:
            return "-1"
        v = self.evaluate(expr, ctx, f"{key}.limit_to_extruder")
        return str(v)

    def limit_to_extruder(self, key):
        """As the frontend sends it: int(round(float(...))) of the global evaluation."""
        expr = self.prop(key, "limit_to_extruder")
        if expr is None:
            return -1
        return int(round(float(self.evaluate(expr, "-1", f"{key}.limit_to_extruder"))))

    def _raw(self, key, ctx):
        if ctx != "-1" and key in self.user_extruder:
            return self.user_extruder[key]
        if key in self.user_global:
            return self.user_global[key]
        defs = (self.extruder_def, self.printer) if ctx != "-1" else (self.printer,)
        for d in defs:
            if key in d:
                d = d[key]
                if "value" in d:
                    v = d["value"]
                    return self.evaluate(v, ctx, f"{key}.value") if isinstance(v, str) else v
                if "default_value" in d:
                    return typed_default(key, d)
                raise FrontendError(f"setting '{key}' has neither value nor default_value")
        raise FrontendError(f"setting '{key}' is not defined for extruder stacks")

    def evaluate(self, expr, ctx, where, extra=None):
        """A setting expression: Python over the other settings, with Cura's helper functions."""
        code = self._code.get(expr)
        if code is None:
            try:
                tree = ast.parse(expr.strip(), mode="eval")
            except SyntaxError as e:
                raise FrontendError(f"{where}: cannot parse expression {expr!r}: {e}") from e
            names = sorted({n.id for n in ast.walk(tree) if isinstance(n, ast.Name)})
            code = (compile(tree, where, "eval"), names)
            self._code[expr] = code
        compiled, names = code
        env = self._functions(ctx)
        for name in names:
            if extra is not None and name in extra:
                env[name] = extra[name]
            elif name in env or name in ("True", "False", "None"):
                continue
            elif self.is_setting(name):
                env[name] = self.value(name, ctx)
        try:
            return eval(compiled, env)  # noqa: S307 - definitions are Cura's own data
        except FrontendError:
            raise
        except Exception as e:
            raise FrontendError(f"{where}: {expr!r} failed: {type(e).__name__}: {e}") from e

    def _functions(self, ctx):
        def extruder_value(position, key):
            position = str(position)
            if position == "-1":
                position = self.extruders[0]
            if position not in self.extruders:
                position = self.extruders[0]
            return self.value(key, position)

        def extruder_values(key):
            return [self.value(key, e) for e in self.extruders]

        def resolve_or_value(key):
            return self.value(key, "-1")

        def any_extruder_with_material(flag):
            # No material metadata here: Cura then answers the default extruder.
            return self.extruders[0]

        return {
            "__builtins__": __builtins__,
            "math": math,
            "extruderValue": extruder_value,
            "extruderValues": extruder_values,
            "resolveOrValue": resolve_or_value,
            "anyExtruderWithMaterial": any_extruder_with_material,
            "anyExtruderNrWithOrDefault": lambda key: self.extruders[0],
            "defaultExtruderPosition": lambda: self.extruders[0],
        }


def typed_default(key, d):
    v = d["default_value"]
    t = d["type"]
    if t == "float" and isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    return v


def parse_typed(origin, d, text):
    t = d["type"]
    if t == "bool":
        low = text.strip().lower()
        if low in ("true", "1", "yes", "on"):
            return True
        if low in ("false", "0", "no", "off"):
            return False
        raise FrontendError(f"{origin}={text}: expected true or false")
    if t in ("float", "int"):
        try:
            return float(text) if t == "float" else int(text)
        except ValueError:
            raise FrontendError(f"{origin}={text}: expected a number ({t})") from None
    if t == "enum":
        if text not in d.get("options", {}):
            raise FrontendError(f"{origin}={text}: not one of {', '.join(d.get('options', {}))}")
        return text
    return text.replace("\\n", "\n") if t == "str" else text


def setting_text(value):
    """How the frontend puts a value on the wire: Python's str()."""
    return str(value)


# --------------------------------------------------------------------------------------------
# Start/end G-code tokens, as the frontend expands them before sending
# --------------------------------------------------------------------------------------------

_TOKEN = re.compile(r"{(?P<condition>if|else|elif|endif)?\s*(?P<expression>.*?)\s*(?:,\s*(?P<extruder>.*))?\s*}(?P<eol>\n?)")
POST_SLICE_TOKENS = ("filament_cost", "print_time", "filament_amount", "filament_weight", "jobname")


def expand_tokens(text, tokens_of, stacks, default_ctx):
    """`{expr}`, `{expr, extruder}` and `{if}`/`{elif}`/`{else}`/`{endif}` lines."""
    out = []
    state = "outside"  # outside | false | true | done
    pos = 0
    for m in _TOKEN.finditer(text):
        if state in ("outside", "true"):
            out.append(text[pos:m.start()])
        pos = m.end()
        cond, expr, ext = m.group("condition"), m.group("expression"), m.group("extruder")
        if cond is None and expr in POST_SLICE_TOKENS:
            if state in ("outside", "true"):
                out.append("{" + expr + "}")
            continue
        evaluate = False
        write = False
        if cond is None:
            evaluate = write = state in ("outside", "true")
        elif cond == "if":
            if state != "outside":
                raise FrontendError("start/end G-code: nested {if} is not supported")
            evaluate = True
        else:
            if state == "outside":
                raise FrontendError(f"start/end G-code: {{{cond}}} without {{if}}")
            if state == "true":
                state = "done"
            if cond == "elif":
                evaluate = state == "false"
            elif cond == "else":
                if state == "false":
                    state = "true"
            elif cond == "endif":
                state = "outside"
        if not evaluate:
            continue
        ctx = default_ctx
        if ext is not None:
            ctx = str(stacks.evaluate(ext, "-1", "start/end G-code extruder", extra=tokens_of("-1")))
        if ctx not in stacks.extruders:
            ctx = "-1"
        value = stacks.evaluate(expr, ctx, f"start/end G-code token {{{expr}}}", extra=tokens_of(ctx))
        if write:
            out.append(str(value) + m.group("eol"))
        else:
            state = "true" if value else "false"
    if state in ("outside", "true"):
        out.append(text[pos:])
    return "".join(out)


# --------------------------------------------------------------------------------------------
# STL input, placed as Cura places a loaded model
# --------------------------------------------------------------------------------------------

def read_stl(path):
    """Triangles as a flat list of floats (x y z per vertex), binary or ASCII STL."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise FrontendError(f"{path}: {e}") from e
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * n and n > 0:
            verts = []
            for i in range(n):
                verts.extend(struct.unpack_from("<9f", data, 84 + 50 * i + 12))
            return verts
    text = data.decode("ascii", errors="replace")
    if not text.lstrip().startswith("solid"):
        raise FrontendError(f"{path}: neither a binary STL (size does not match its triangle count) nor ASCII ('solid')")
    verts = []
    for lineno, line in enumerate(text.splitlines(), 1):
        parts = line.split()
        if parts and parts[0] == "vertex":
            if len(parts) != 4:
                raise FrontendError(f"{path}:{lineno}: 'vertex' needs three numbers")
            try:
                verts.extend(float(p) for p in parts[1:])
            except ValueError:
                raise FrontendError(f"{path}:{lineno}: bad number in '{line.strip()}'") from None
    if not verts or len(verts) % 9:
        raise FrontendError(f"{path}: no complete triangles in the ASCII STL")
    return verts


def place_on_plate(verts):
    """Cura centres a loaded model on the plate (bounding-box centre at x=y=0) and drops it to z=0.

    Cura's scene is Y-up and StartSliceJob turns it back to Z-up, so the engine receives the
    file's own axes, shifted; with machine_center_is_zero off the engine adds half the bed.
    """
    xs, ys, zs = verts[0::3], verts[1::3], verts[2::3]
    cx = (min(xs) + max(xs)) / 2
    cy = (min(ys) + max(ys)) / 2
    z0 = min(zs)
    out = []
    for i in range(0, len(verts), 3):
        out += (verts[i] - cx, verts[i + 1] - cy, verts[i + 2] - z0)
    size = (max(xs) - min(xs), max(ys) - min(ys), max(zs) - min(zs))
    return struct.pack(f"<{len(out)}f", *out), size


# --------------------------------------------------------------------------------------------
# Processes
# --------------------------------------------------------------------------------------------

def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def wait_listening(port, proc, timeout_s, what):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if proc.poll() is not None:
            raise RunFailure(f"{what} exited with status {proc.returncode} before listening on port {port}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.02)
    raise RunFailure(f"{what} did not listen on port {port} within {timeout_s} s")


def stop(proc):
    """As Cura stops a backend plugin: terminate and wait. Returns the exit status."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


# --------------------------------------------------------------------------------------------
# The slice
# --------------------------------------------------------------------------------------------

def build_settings(args, defs_dir):
    printer = load_definition(os.path.join(defs_dir, "fdmprinter.def.json"))
    extruder = load_definition(os.path.join(defs_dir, "fdmextruder.def.json"))
    plugin = None
    extra = {}
    if args.maam != "absent":
        plugin_id, version, prefix, pdefs = plugin_definitions(args.package)
        plugin = {"id": plugin_id, "version": version, "prefix": prefix}
        extra.update(pdefs)
    stacks = Stacks(printer, extruder, extra)
    if plugin is not None:
        enable = plugin["prefix"] + "maam_enable"
        if enable not in stacks.printer:
            raise FrontendError(f"{args.package}: the package defines no maam_enable setting")
        stacks.set_user(enable, "true" if args.maam == "on" else "false")
        if args.machine:
            stacks.set_user(plugin["prefix"] + "maam_machine", args.machine, origin="--machine")
    elif args.machine:
        raise FrontendError("--machine names a maam machine profile: it needs --maam on or off")
    for item in args.setting:
        if "=" not in item:
            raise FrontendError(f"--setting {item}: expected KEY=VALUE")
        key, text = item.split("=", 1)
        key = key.strip()
        if plugin is not None and key.startswith("maam_"):
            key = plugin["prefix"] + key
        elif key.startswith("maam_"):
            raise FrontendError(f"--setting {key}: maam's settings exist only with --maam on or off")
        stacks.set_user(key, text, origin=f"--setting {item.split('=', 1)[0].strip()}")
    return stacks, plugin


def replacement_tokens(stacks, ctx, keys):
    """What the frontend's _buildReplacementTokens gives: every value plus a few extras."""
    tokens = {k: stacks.value(k, ctx) for k in keys}
    tokens.update({
        "material_id": "", "material_type": "", "material_name": "", "material_brand": "",
        "quality_name": "", "quality_changes_name": None,
        "print_bed_temperature": tokens["material_bed_temperature"],
        "print_temperature": tokens["material_print_temperature"],
        "travel_speed": tokens["speed_travel"],
        "time": time.strftime("%H:%M:%S"),
        "date": time.strftime("%d-%m-%Y"),
        "day": ["Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"][int(time.strftime("%w"))],
        "initial_extruder_nr": int(stacks.extruders[0]),
    })
    return tokens


# Settings engine 5.5 reads that the 5.8 definitions renamed or dropped, derived as 5.5 did.
def engine_55_compat(stacks):
    return {
        "brim_outside_only": stacks.value("brim_location", "0") == "outside",
        "support_interface_skip_height": stacks.value("layer_height", "-1"),
    }


# The settings of the engine's that shape maam's plan (planner/include/maam/machine/host_settings.hpp).
HOST_SETTING_KEYS = ("machine_width", "machine_depth", "machine_center_is_zero", "material_diameter", "line_width",
                     "layer_height")


def build_slice(Arcus, sock, stacks, plugin, plugin_port, mesh_bytes, mesh_name):
    msg = sock.createMessage("cura.proto.Slice")
    global_tokens = replacement_tokens(stacks, "-1", stacks.global_keys())
    ext_tokens = replacement_tokens(stacks, "0", stacks.extruder_keys())
    tokens = {"-1": global_tokens, "0": ext_tokens}

    g = dict(global_tokens)
    start = re.sub(r";.+?(\n|$)", "\n", g["machine_start_gcode"])
    if g["material_bed_temp_prepend"]:
        names = ["material_bed_temperature", "material_bed_temperature_layer_0"]
        g["material_bed_temp_prepend"] = re.search(r"\{(%s)(,\s?\w+)?\}" % "|".join(names), start) is None
    if g["material_print_temp_prepend"]:
        names = ["material_print_temperature", "material_print_temperature_layer_0", "default_material_print_temperature",
                 "material_initial_print_temperature", "material_final_print_temperature",
                 "material_standby_temperature", "print_temperature"]
        g["material_print_temp_prepend"] = re.search(r"\{(%s)(,\s?\w+)?\}" % "|".join(names), start) is None
    initial = stacks.extruders[0]
    g["machine_start_gcode"] = expand_tokens(g["machine_start_gcode"], tokens.get, stacks, initial)
    g["machine_end_gcode"] = expand_tokens(g["machine_end_gcode"], tokens.get, stacks, initial)
    g["nozzle_offsetting_for_disallowed_areas"] = True  # a machine metadata entry, True by default
    g.update(engine_55_compat(stacks))
    gs = msg.getMessage("global_settings")
    for key, value in g.items():
        s = gs.addRepeatedMessage("settings")
        s.name = key
        s.value = setting_text(value).encode("utf-8")

    for key in stacks.global_keys():
        lim = stacks.limit_to_extruder(key)
        if lim >= 0:
            le = msg.addRepeatedMessage("limit_to_extruder")
            le.name = key
            le.extruder = lim

    e = dict(ext_tokens)
    e["material_guid"] = ""
    e["machine_extruder_start_code"] = expand_tokens(e["machine_extruder_start_code"], tokens.get, stacks, "0")
    e["machine_extruder_end_code"] = expand_tokens(e["machine_extruder_end_code"], tokens.get, stacks, "0")
    e.update(engine_55_compat(stacks))
    em = msg.addRepeatedMessage("extruders")
    em.id = 0
    es = em.getMessage("settings")
    for key, value in e.items():
        if key not in engine_55_compat(stacks) and not (stacks.definition(key) and stacks.per_extruder(key)):
            continue
        s = es.addRepeatedMessage("settings")
        s.name = key
        s.value = setting_text(value).encode("utf-8")

    if plugin is not None:
        p = msg.addRepeatedMessage("engine_plugins")
        p.id = POSTPROCESS_MODIFY_SLOT
        p.address = "127.0.0.1"
        p.port = plugin_port
        p.plugin_name = plugin["id"]
        p.plugin_version = plugin["version"]

    group = msg.addRepeatedMessage("object_lists")
    obj = group.addRepeatedMessage("objects")
    obj.id = 1
    obj.name = mesh_name
    obj.vertices = mesh_bytes
    s = obj.addRepeatedMessage("settings")
    s.name = "extruder_nr"
    s.value = setting_text(stacks.value("extruder_nr", "0")).encode("utf-8")
    return msg, g


def make_listener(Arcus):
    """Counts the messages the socket has queued. python3-arcus 4.13's takeNextMessage() blocks
    on an empty queue, so a message is taken only after the socket announced it (as Cura does)."""
    class Listener(Arcus.SocketListener):
        def __init__(self):
            super().__init__()
            self.lock = threading.Lock()
            self.received = 0
            self.errors = []

        def stateChanged(self, state):
            pass

        def messageReceived(self):
            with self.lock:
                self.received += 1

        def error(self, err):
            with self.lock:
                self.errors.append(err.getErrorMessage())

    return Listener()


def listen(Arcus, proto_path):
    last_error = "unknown"
    for _ in range(5):  # a just-used port may not bind again: try another
        sock = Arcus.Socket()
        listener = make_listener(Arcus)
        sock.addListener(listener)
        if not sock.registerAllMessageTypes(proto_path):
            raise FrontendError(f"{proto_path}: python3-arcus cannot load it: {sock.getLastError().getErrorMessage()}")
        port = free_port()
        sock.listen("127.0.0.1", port)
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            state = sock.getState()
            if state == Arcus.SocketState.Listening:
                return sock, listener, port
            if state == Arcus.SocketState.Error:
                break
            time.sleep(0.01)
        last_error = "; ".join(listener.errors) or f"state {sock.getState()}"
    raise FrontendError(f"cannot listen for the engine on 127.0.0.1: {last_error}")


def run_engine(Arcus, args, proto_path, build_message, log):
    """Listen, start the engine, send the slice, collect every message until it is done."""
    sock, listener, port = listen(Arcus, proto_path)
    start = time.monotonic()
    engine = subprocess.Popen([args.engine, "connect", f"127.0.0.1:{port}"], stdin=subprocess.DEVNULL,
                              stdout=log, stderr=subprocess.STDOUT, cwd=args.workdir)
    result = {"prefix": [], "layers": [], "layer_optimized": 0, "progress": 0, "estimates": None,
              "finished": False, "engine_status": None, "timed_out": False}
    sent = False
    taken = 0
    deadline = start + args.timeout
    ended_at = None
    while True:
        now = time.monotonic()
        if now > deadline:
            engine.kill()
            result["timed_out"] = True
            break
        state = sock.getState()
        if not sent and state == Arcus.SocketState.Connected:
            sock.sendMessage(build_message(sock))
            sent = True
        with listener.lock:
            pending = listener.received - taken
        if pending > 0:
            m = sock.takeNextMessage()
            taken += 1
            if m is not None:
                handle(m, result)
            else:
                result["empty_takes"] = result.get("empty_takes", 0) + 1
            continue
        if engine.poll() is not None or state in (Arcus.SocketState.Closed, Arcus.SocketState.Error):
            # The socket can report Closed before the last messages were announced: wait a little.
            ended_at = ended_at or now
            if now - ended_at > 1.0:
                break
        time.sleep(0.002)
    try:
        result["engine_status"] = engine.wait(timeout=30)
    except subprocess.TimeoutExpired:
        engine.kill()
        result["engine_status"] = engine.wait()
    result["seconds"] = time.monotonic() - start
    result["sent"] = sent
    result["socket_errors"] = list(listener.errors)
    result["taken"] = [listener.received, taken, result.get("empty_takes", 0)]
    return result


def handle(m, result):
    name = m.getTypeName()
    if name == "cura.proto.GCodeLayer":
        result["layers"].append(m.data.decode("utf-8", "replace"))
    elif name == "cura.proto.GCodePrefix":
        result["prefix"].append(m.data.decode("utf-8", "replace"))
        result["prefix_after_chunks"] = len(result["layers"])
    elif name == "cura.proto.LayerOptimized":
        result["layer_optimized"] += 1
    elif name == "cura.proto.Progress":
        result["progress"] += 1
    elif name == "cura.proto.PrintTimeMaterialEstimates":
        fields = ("time_none", "time_inset_0", "time_inset_x", "time_skin", "time_support", "time_skirt",
                  "time_infill", "time_support_infill", "time_travel", "time_retract",
                  "time_support_interface", "time_prime_tower")
        times = {f: getattr(m, f) for f in fields}
        materials = [m.getRepeatedMessage("materialEstimates", i).material_amount
                     for i in range(m.repeatedMessageCount("materialEstimates"))]
        result["estimates"] = {"times": times, "material_mm3": materials}
    elif name == "cura.proto.SlicingFinished":
        result["finished"] = True


def assemble(result, stacks, mesh_name, user_settings):
    """The file as the frontend writes it: the prefix goes on top of the layers (each prefix
    message is inserted at the front), post-slice tokens are replaced, and the settings block
    closes the file."""
    parts = list(result["layers"])
    for p in result["prefix"]:
        parts.insert(0, p)
    est = result["estimates"] or {"times": {}, "material_mm3": []}
    seconds = int(sum(est["times"].values()))
    print_time = "%02d:%02d:%02d" % (seconds // 3600, (seconds // 60) % 60, seconds % 60)
    radius = stacks.value("material_diameter", "0") / 2
    lengths = [round(a / (math.pi * radius ** 2) / 1000, 2) for a in est["material_mm3"]]
    replace = {"{print_time}": print_time, "{filament_amount}": str(lengths),
               "{filament_weight}": str([0.0] * len(lengths)), "{filament_cost}": str([0.0] * len(lengths)),
               "{jobname}": os.path.splitext(mesh_name)[0]}
    out = []
    for p in parts:
        for k, v in replace.items():
            p = p.replace(k, v)
        out.append(p)
    return "".join(out) + settings_block(user_settings)


def is_subsequence(part, whole):
    """True when `part` is `whole` with some items left out, the rest in order and unchanged."""
    it = iter(whole)
    return all(any(p == w for w in it) for p in part)


def layer_gap(gcode):
    """None when every layer is there once and in order: 0..LAYER_COUNT-1, after the raft's
    negative layers (which run consecutively); else what is wrong."""
    m = re.search(r"^;LAYER_COUNT:(\d+)$", gcode, re.M)
    if m is None:
        return None if ";LAYER:" not in gcode else "layers but no ;LAYER_COUNT"
    count = int(m.group(1))
    numbers = [int(n) for n in re.findall(r"^;LAYER:(-?\d+)$", gcode, re.M)]
    raft = [n for n in numbers if n < 0]
    model = numbers[len(raft):]
    if numbers[:len(raft)] != raft or any(b != a + 1 for a, b in zip(raft, raft[1:])):
        return f"raft layers out of order: {raft}"
    if model != list(range(count)):
        missing = sorted(set(range(count)) - set(model))
        return f"{len(model)} of {count} layers (missing {missing[:5]}), or out of order"
    return None


def incomplete(result, gcode):
    """None when a finished slice came back whole: its header, its estimates, every layer and the
    end code (the engine closes every file with ";End of Gcode"); else what is missing. A lost
    header or estimate changes the file as much as a lost layer."""
    if not result["prefix"]:
        return "the header (GCodePrefix) did not arrive"
    if result["estimates"] is None:
        return "the print time and material estimates did not arrive"
    if not re.search(r"^;End of Gcode$", gcode, re.M):
        return "the end code (';End of Gcode') did not arrive"
    return layer_gap(gcode)


def settings_block(user_settings):
    """The frontend closes the file with its profile, serialised as `;SETTING_3` comment lines
    of at most 80 characters. Without Cura's profile containers this writes the user's changes."""
    prefix = ";SETTING_3 "
    payload = json.dumps(user_settings, sort_keys=True)
    payload = payload.replace("\\", "\\\\").replace("\n", "\\n").replace("\r", "\\r")
    width = 80 - len(prefix)
    return "".join(prefix + payload[i:i + width] + "\n" for i in range(0, len(payload), width))


def main(argv):
    ap = argparse.ArgumentParser(prog="installer/real-engine.sh slice",
                                 description="Slice an STL with the released CuraEngine as Cura would.")
    ap.add_argument("--engine", required=True, help="the CuraEngine binary")
    ap.add_argument("--proto", required=True, help="the engine's Cura.proto")
    ap.add_argument("--definitions", required=True, help="folder with fdmprinter.def.json and fdmextruder.def.json")
    ap.add_argument("--package", required=True, help="the Cura package folder (plugin.json, *.def.json)")
    ap.add_argument("--plugin", help="the maam-plugin binary (needed unless --maam absent)")
    ap.add_argument("--profiles", help="machine profile folder for the plugin")
    ap.add_argument("--plugin-arg", action="append", default=[], metavar="ARG",
                    help="one more argument for the plugin's command line (repeatable)")
    ap.add_argument("--stl", required=True)
    ap.add_argument("--output", required=True)
    ap.add_argument("--maam", choices=("on", "off", "absent"), default="on")
    ap.add_argument("--machine", help="maam machine profile (maam_machine)")
    ap.add_argument("--setting", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--summary", help="write a JSON summary of the run here")
    ap.add_argument("--timeout", type=float, default=1800, help="seconds for the whole slice")
    args = ap.parse_args(argv)

    try:
        import Arcus  # Debian's python3-arcus
    except ImportError as e:
        raise FrontendError(f"python3-arcus is not importable by {sys.executable}: {e}") from e
    for path, what in ((args.engine, "--engine"), (args.proto, "--proto"), (args.stl, "--stl")):
        if not os.path.isfile(path):
            raise FrontendError(f"{what} {path}: no such file")
    if args.maam != "absent" and not (args.plugin and os.access(args.plugin, os.X_OK)):
        raise FrontendError(f"--plugin {args.plugin}: not an executable (build it with installer/setup.sh build)")

    args.proto = os.path.abspath(args.proto)  # python3-arcus resolves a relative path to nothing
    stacks, plugin = build_settings(args, args.definitions)
    verts = read_stl(args.stl)
    mesh_bytes, size = place_on_plate(verts)
    mesh_name = os.path.basename(args.stl)
    user_settings = {"global": {k: setting_text(v) for k, v in sorted(stacks.user_global.items())},
                     "extruder_0": {k: setting_text(v) for k, v in sorted(stacks.user_extruder.items())}}

    out_dir = os.path.dirname(os.path.abspath(args.output))
    os.makedirs(out_dir, exist_ok=True)
    engine_log_path = args.output + ".engine.log"
    plugin_log_path = args.output + ".plugin.log"
    summary = {"stl": args.stl, "maam": args.maam, "triangles": len(verts) // 9,
               "model_size_mm": [round(s, 4) for s in size], "engine_log": engine_log_path}
    plugin_proc = None
    plugin_port = 0
    failures = []
    with tempfile.TemporaryDirectory(prefix="maam_real_engine_") as work:
        args.workdir = work
        if plugin is not None:
            plugin_port = free_port()
            cmd = [args.plugin] + (["--profiles", args.profiles] if args.profiles else [])
            cmd += args.plugin_arg + ["--address", "127.0.0.1", "--port", str(plugin_port)]
            plugin_log = open(plugin_log_path, "w")
            plugin_proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=plugin_log, stderr=subprocess.STDOUT)
            summary["plugin_log"] = plugin_log_path
            try:
                wait_listening(plugin_port, plugin_proc, 10, f"maam-plugin ({args.plugin})")
            except FrontendError:
                stop(plugin_proc)
                raise
        try:
            def build_message(sock):
                msg, global_values = build_slice(Arcus, sock, stacks, plugin, plugin_port, mesh_bytes, mesh_name)
                # The engine's own settings the plugin reads (global wins, as in its broadcast), so
                # that maam-plan and maam-host can be given the same.
                summary["host_settings"] = {k: setting_text(global_values[k]) for k in HOST_SETTING_KEYS
                                            if k in global_values}
                return msg

            # python3-arcus has been seen (once in about a hundred slices) to lose one message in
            # mid-stream: a G-code chunk, or the header. A slice that does not all come back is
            # run again, and every such attempt is reported; a gap that persists is a failure.
            retries = []
            lost = []  # the chunks of each attempt that had a gap
            for attempt in range(1, 4):
                with open(engine_log_path, "w") as log:
                    result = run_engine(Arcus, args, args.proto, build_message, log)
                gcode = assemble(result, stacks, mesh_name, user_settings)
                gap = None
                if result["engine_status"] == 0 and result["finished"]:
                    gap = incomplete(result, gcode)
                if gap is None or (plugin_proc is not None and plugin_proc.poll() is not None):
                    break
                retries.append({"attempt": attempt, "gap": gap, "chunks": len(result["layers"]),
                                "socket_errors": result["socket_errors"], "taken": result["taken"]})
                lost.append(result["layers"])
                print(f"real-engine: warning: {args.output}: {gap}; slicing again", file=sys.stderr)
            # Engine and plugin answer the same slice with the same chunks. An attempt whose chunks
            # are the complete attempt's with whole chunks left out lost messages on the way to
            # the frontend; one whose chunks differ got other text from the engine.
            for r, layers in zip(retries, lost):
                r["only_whole_chunks_lost"] = gap is None and is_subsequence(layers, result["layers"])
            summary["retries"] = retries
            if gap is not None:
                failures.append(f"the layers are incomplete after {attempt} attempts: {gap}")
        finally:
            if plugin_proc is not None:
                alive = plugin_proc.poll() is None
                status = stop(plugin_proc)
                summary["plugin_alive_after_slice"] = alive
                summary["plugin_status"] = status
                if not alive:
                    failures.append(f"maam-plugin exited during the slice with status {status} (log: {plugin_log_path})")

    summary.update({
        "engine_status": result["engine_status"], "finished": result["finished"],
        "engine_seconds": round(result["seconds"], 3), "gcode_chunks": len(result["layers"]),
        "prefix_messages": len(result["prefix"]), "layer_messages": result["layer_optimized"],
        # Where the engine sent its header (it flushes the G-code after each layer): the chunks
        # before it, and the first line of each chunk after it.
        "prefix_after_chunks": result.get("prefix_after_chunks"),
        "chunks_after_prefix": [c.split("\n", 1)[0] for c in result["layers"][result.get("prefix_after_chunks", 0):]],
        "socket_errors": result["socket_errors"], "messages_announced_taken_empty": result["taken"],
        "estimates": result["estimates"],
    })
    if result["timed_out"]:
        failures.append(f"the engine did not finish within {args.timeout} s and was killed")
    elif not result["sent"]:
        failures.append("the engine never connected")
    if result["timed_out"]:
        pass
    elif result["engine_status"] != 0:
        failures.append(f"the engine exited with status {result['engine_status']} (log: {engine_log_path})")
    elif not result["finished"]:
        failures.append(f"the engine ended without SlicingFinished (log: {engine_log_path})")
    with open(args.output, "w", encoding="utf-8", newline="") as f:
        f.write(gcode)
    summary["lines"] = gcode.count("\n")
    summary["bytes"] = len(gcode.encode("utf-8"))
    summary["failures"] = failures
    if args.summary:
        with open(args.summary, "w") as f:
            json.dump(summary, f, indent=1, sort_keys=True)
    print(f"real-engine: {args.output}: {summary['lines']} lines, {summary['gcode_chunks']} chunks, "
          f"{summary['layer_messages']} layers, engine {summary['engine_seconds']} s, maam {args.maam}", file=sys.stderr)
    for f_ in failures:
        print(f"real-engine: error: {f_}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    try:
        code = main(sys.argv[1:])
    except FrontendError as e:
        print(f"real-engine: error: {e}", file=sys.stderr)
        code = 1 if isinstance(e, RunFailure) else 2
    sys.stdout.flush()
    sys.stderr.flush()
    # python3-arcus may hang closing a socket whose peer is gone: leave without tearing down.
    os._exit(code)
