#!/usr/bin/env python3
"""The Cura-side package's registration rule, against stand-ins for the two frontend classes it
uses (Debian has no Cura with backend plugins). The stand-in BackendPlugin does what the real one
does with usePlugin(): start() runs the process only when it says yes, and the slice job registers
the plugin for the engine only when it says yes.

Usage: backend_plugin_test.py installer/cura/maam
"""
import importlib.util
import os
import shutil
import stat
import sys
import tempfile
import types
import unittest
from pathlib import Path

PACKAGE = Path(sys.argv.pop(1)).resolve()


class FakeStack:
    def __init__(self, values):
        self.values = values

    def getProperty(self, key, prop):
        assert prop == "value"
        return self.values.get(key)


class FakeApp:
    stack = None

    @classmethod
    def getInstance(cls):
        return cls

    @classmethod
    def getGlobalContainerStack(cls):
        return cls.stack


class FakeBackendPlugin:
    def __init__(self):
        self._plugin_command = None
        self._supported_slots = []
        self._is_running = False

    def getPluginId(self):
        return "maam"

    def getVersion(self):
        return "0.1.0"

    def isRunning(self):
        return self._is_running

    def usePlugin(self):
        return True

    def start(self):
        if not self.usePlugin():
            return False
        self._is_running = True
        return True


def install_fakes():
    logger = types.SimpleNamespace(error=lambda *a: None, info=lambda *a: None, warning=lambda *a: None)
    modules = {
        "UM": types.ModuleType("UM"),
        "UM.Logger": types.ModuleType("UM.Logger"),
        "cura": types.ModuleType("cura"),
        "cura.BackendPlugin": types.ModuleType("cura.BackendPlugin"),
        "cura.CuraApplication": types.ModuleType("cura.CuraApplication"),
    }
    modules["UM.Logger"].Logger = logger
    modules["cura.BackendPlugin"].BackendPlugin = FakeBackendPlugin
    modules["cura.CuraApplication"].CuraApplication = FakeApp
    sys.modules.update(modules)


def load_plugin(folder):
    spec = importlib.util.spec_from_file_location("maam_package_under_test", folder / "__init__.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.register(None)["backend_plugin"]


class Registration(unittest.TestCase):
    def setUp(self):
        install_fakes()
        self.dir = Path(tempfile.mkdtemp(prefix="maam_cura_"))
        shutil.copy(PACKAGE / "__init__.py", self.dir / "__init__.py")
        FakeApp.stack = FakeStack({})

    def tearDown(self):
        shutil.rmtree(self.dir)

    def binary(self, executable=True):
        path = self.dir / "maam-plugin"
        path.write_text("#!/bin/sh\n")
        os.chmod(path, 0o755 if executable else 0o644)
        return path

    def test_missing_binary_is_never_started_nor_registered(self):
        plugin = load_plugin(self.dir)
        FakeApp.stack = FakeStack({"_plugin__maam__0_1_0__maam_enable": True})
        self.assertFalse(plugin.start())
        self.assertFalse(plugin.usePlugin())

    def test_process_runs_whatever_the_checkbox_registration_follows_it(self):
        self.binary()
        plugin = load_plugin(self.dir)
        FakeApp.stack = FakeStack({"_plugin__maam__0_1_0__maam_enable": False})
        self.assertFalse(plugin.usePlugin(), "not running yet")
        self.assertTrue(plugin.start(), "started with the checkbox off, so ticking it later finds it running")
        self.assertFalse(plugin.usePlugin(), "checkbox off: not registered")
        FakeApp.stack.values["_plugin__maam__0_1_0__maam_enable"] = True
        self.assertTrue(plugin.usePlugin(), "checkbox on and running: registered")
        plugin._is_running = False
        self.assertFalse(plugin.usePlugin(), "a plugin that died is not registered")

    def test_lost_executable_bit_is_restored(self):
        path = self.binary(executable=False)
        plugin = load_plugin(self.dir)
        self.assertTrue(os.stat(path).st_mode & stat.S_IXUSR)
        self.assertTrue(plugin.start())

    def test_unreadable_checkbox_registers_a_running_plugin(self):
        self.binary()
        plugin = load_plugin(self.dir)
        plugin.start()
        FakeApp.stack = None
        self.assertTrue(plugin.usePlugin())
        FakeApp.stack = FakeStack({"maam_enable": False})
        self.assertFalse(plugin.usePlugin())


if __name__ == "__main__":
    unittest.main(verbosity=2)
