// Scripta 0.1.0 as published names its no-op types CellVisualDataInfo/PointVisualDataInfo;
// engine 5.5 was written against the shorter names. This shim sits first on the include path.
#pragma once
#include_next <scripta/logger.h>

namespace scripta {
using CellVDI = CellVisualDataInfo;
using PointVDI = PointVisualDataInfo;
}  // namespace scripta
