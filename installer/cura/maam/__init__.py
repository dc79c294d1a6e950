# The Cura side of maam: a backend plugin that Cura starts (it appends --address and --port)
# and announces to the engine for the postprocess slot, plus the settings it adds.
import os
import platform
import stat
from pathlib import Path

from UM.Logger import Logger
from cura.BackendPlugin import BackendPlugin

POSTPROCESS_MODIFY_SLOT = 101


class MaamBackendPlugin(BackendPlugin):
    def __init__(self) -> None:
        super().__init__()
        here = Path(__file__).parent
        self.definition_file_paths = [here.joinpath("maam_settings.def.json").as_posix()]
        self._binary = here.joinpath("maam-plugin.exe" if platform.system() == "Windows" else "maam-plugin")
        self._binary_usable = self._prepare_binary()
        self._plugin_command = [self._binary.as_posix(), "--profiles", here.joinpath("machine_profiles").as_posix()]
        self._supported_slots = [POSTPROCESS_MODIFY_SLOT]
        self._starting = False

    def _prepare_binary(self) -> bool:
        if not self._binary.is_file():
            Logger.error(f"maam: backend binary missing at {self._binary.as_posix()}; 5-axis planning is off")
            return False
        if platform.system() == "Windows":
            return True
        # Archives do not always keep the executable bit.
        mode = os.stat(self._binary).st_mode
        if not mode & stat.S_IXUSR:
            try:
                os.chmod(self._binary, mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
            except OSError as e:
                Logger.error(f"maam: cannot make {self._binary.as_posix()} executable ({e}); 5-axis planning is off")
                return False
        return os.access(self._binary, os.X_OK)

    def _checkbox(self):
        """The user's 5-axis checkbox: True, False, or None when it cannot be read."""
        try:
            from cura.CuraApplication import CuraApplication
            stack = CuraApplication.getInstance().getGlobalContainerStack()
        except Exception:
            return None
        if stack is None:
            return None
        version = str(self.getVersion()).replace(".", "_")
        for key in (f"_plugin__{self.getPluginId().lower()}__{version}__maam_enable", "maam_enable"):
            value = stack.getProperty(key, "value")
            if value is not None:
                return bool(value)
        return None

    def usePlugin(self) -> bool:
        # The engine aborts the slice when a registered plugin is not listening: only a plugin that
        # can serve it is registered, so a broken one never stops slicing. The process itself is
        # started whatever the checkbox says (start() asks too), so ticking it later finds it running.
        if not self._binary_usable:
            return False
        if self._starting:
            return True
        if not self.isRunning():
            return False
        # Unreadable checkbox: register while running; the plugin reads the checkbox from the
        # settings broadcast and passes the G-code through unchanged when it is off.
        return self._checkbox() is not False

    def start(self) -> bool:
        self._starting = True
        try:
            return super().start()
        finally:
            self._starting = False


def getMetaData():
    return {}


def register(app):
    return {"backend_plugin": MaamBackendPlugin()}
