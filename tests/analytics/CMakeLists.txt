# The conflict record (src/analytics): the recorder on hand-made frames (every column against
# its hand-computed value) and the SQLite store (schema, migrations, hostile values, retention,
# a kill mid-run).
p2cws_add_test(test_analytics SOURCES test_recorder.cpp test_store.cpp
  LIBS p2cws_analytics SQLite::SQLite3)
