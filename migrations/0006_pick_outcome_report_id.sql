-- binpick schema 6: idempotent outcome reports (ReportPickOutcomeRequest.report_id). A retried report (a replica
-- lost between receipt and reply, the client's retry policy sending it again, maybe to another replica) finds its
-- row by (cell, report_id) and adds none. Rows without an id ('': reported before this schema, or by a client that
-- sends none) are not deduplicated.
ALTER TABLE pick_outcomes ADD COLUMN report_id TEXT NOT NULL DEFAULT '';
CREATE UNIQUE INDEX pick_outcomes_by_report ON pick_outcomes(cell, report_id) WHERE report_id <> '';
