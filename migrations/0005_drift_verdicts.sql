-- binpick schema 5: the last drift verdict of each cell (CalibrationService.VerifySensorToWorld: the active
-- SENSOR_TO_WORLD calibration against a new measurement), for the web console's overview. One row per cell, replaced
-- by every verification; SI units like the rest of the schema.
CREATE TABLE drift_verdicts (
  cell                 TEXT PRIMARY KEY REFERENCES resources(name) ON DELETE CASCADE,
  calibration          TEXT NOT NULL,      -- the active calibration that was checked
  calibration_revision INTEGER NOT NULL,
  translation_m        REAL NOT NULL,      -- |p_WS_new - p_WS_active|
  rotation_rad         REAL NOT NULL,      -- angle of R_WS_active^T R_WS_new
  max_displacement_m   REAL NOT NULL,      -- largest move of a working-volume corner
  rms_m                REAL NOT NULL,      -- residual of the new measurement
  alarm                INTEGER NOT NULL CHECK (alarm IN (0, 1)),
  time_us              INTEGER NOT NULL
);
