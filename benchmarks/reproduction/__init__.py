"""The paper's experiments: the flights (``flights``), the Lu III diagnosis (``lu3_diagnosis``), the
report and its Markdown (``report``, ``cells``, ``markdown``) and the whole run (``run``)."""
