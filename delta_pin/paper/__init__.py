"""The paper's reproduction: its tables, the acceptance checks, the reproduce job, the study
and the figures."""
