-- binpick schema 4: grasps a cell did not attempt (ReportPickOutcome outcome NOT_ATTEMPTED: its robot-side check
-- refused the move). Stored with success = 0 and attempted = 0; statistics and the failed-grasp memory read only
-- attempted rows. Rows reported before this schema were all attempts.
ALTER TABLE pick_outcomes ADD COLUMN attempted INTEGER NOT NULL DEFAULT 1 CHECK (attempted IN (0, 1));
