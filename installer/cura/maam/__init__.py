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
        binary = here.joinpath("maam-plugin.exe" if platform.system() == "Windows" else "maam-plugin")
        if not binary.exists():
            Logger.error(f"maam: backend binary missing at {binary.as_posix()}")
        elif platform.system() != "Windows":
            # Archives do not always keep the executable bit.
            mode = os.stat(binary).st_mode
            if not mode & stat.S_IXUSR:
                os.chmod(binary, mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
        self._plugin_command = [binary.as_posix(), "--profiles", here.joinpath("machine_profiles").as_posix()]
        self._supported_slots = [POSTPROCESS_MODIFY_SLOT]


def getMetaData():
    return {}


def register(app):
    return {"backend_plugin": MaamBackendPlugin()}
