"""The study on disk: the Parquet schema, parts, fingerprints and atomic writes
(:mod:`navexp.study.store`, :mod:`navexp.study.fingerprint`), apart from running one
sweep point and storing it (:mod:`navexp.study.sweep_point`)."""
