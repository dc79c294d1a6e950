"""Checks a built .curapackage: the layout Cura expects, valid JSON, the settings the plugin
reads, and a profile choice for every shipped machine profile."""
import json
import os
import sys
import zipfile

package, profiles = sys.argv[1], sys.argv[2]
z = zipfile.ZipFile(package)
names = set(z.namelist())
required = ["package.json", "files/plugins/maam/plugin.json", "files/plugins/maam/__init__.py",
            "files/plugins/maam/maam_settings.def.json", "files/plugins/maam/maam-plugin",
            "files/plugins/maam/machine_profiles/reference_platform_bc.json"]
missing = [n for n in required if n not in names]
if missing:
    sys.exit(f"missing from {package}: {missing}")
for n in names:
    if n.endswith(".json"):
        try:
            json.loads(z.read(n))
        except ValueError as e:
            sys.exit(f"{n}: invalid JSON: {e}")
plugin = json.loads(z.read("files/plugins/maam/plugin.json"))
# Backend plugins came with Cura 5.5 (SDK 8.5.0): no "api" that would claim 5.0 to 5.4 too.
assert plugin["id"] == "maam" and "api" not in plugin, plugin
assert plugin["supported_sdk_versions"] and all(v.startswith("8.") and int(v.split(".")[1]) >= 5
                                                for v in plugin["supported_sdk_versions"]), plugin
meta = json.loads(z.read("package.json"))
assert meta["package_id"] == "maam" and meta["sdk_version"] == 8 and meta["sdk_version_semver"] == "8.5.0", meta
settings = json.loads(z.read("files/plugins/maam/maam_settings.def.json"))["maam"]["children"]
for key, kind in [("maam_enable", "bool"), ("maam_machine", "enum"), ("maam_profile_file", "str"),
                  ("maam_singular_angle", "float"), ("maam_collision", "bool")]:
    assert settings[key]["type"] == kind, key
assert settings["maam_machine"]["default_value"] == "reference_platform_bc"
assert settings["maam_singular_angle"]["default_value"] == 0, "the profile's angle unless the user changes it"
shipped = {f[:-5] for f in os.listdir(profiles) if f.endswith(".json") and not f.endswith(".schema.json")}
offered = set(settings["maam_machine"]["options"])
if shipped - offered:
    sys.exit(f"shipped profiles not offered by maam_machine: {sorted(shipped - offered)}")
init = z.read("files/plugins/maam/__init__.py").decode()
assert "BackendPlugin" in init and "101" in init and "def register" in init and "definition_file_paths" in init
assert "def usePlugin" in init, "a missing binary or an unticked checkbox must not register the plugin"
info = z.getinfo("files/plugins/maam/maam-plugin")
print(f"{package}: {len(names)} files, plugin binary {info.file_size} bytes")
