"""Schemathesis hooks of scripts/contract-fuzz.sh (loaded through SCHEMATHESIS_HOOKS).

POST /impact/batch and /impact/batch/ndjson also take application/x-ndjson: one /impact
request a line, the line's schema being ImpactRequest. Schemathesis has no serializer for that
media type, so the generated value (one request, or in negative mode anything at all) is sent
as one JSON line. An ndjson body of any content is answered 200 with one line per request
(a bad line is that index's problem), which is what the checks then see.
"""
import json

import schemathesis


@schemathesis.serializer("application/x-ndjson")
def ndjson_serializer(ctx, value):
    return (json.dumps(value) + "\n").encode()

