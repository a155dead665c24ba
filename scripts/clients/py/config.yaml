# openapi-python-client configuration of scripts/client-check.sh: a fixed package name, whatever
# the document's title.
project_name_override: head-impact-client
package_name_override: head_impact_client
# The plots, the batch stream and the CSV tables are bytes to this generator (it decodes JSON
# and plain text only; a text/csv request body, the study's, it cannot generate at all).
content_type_overrides:
  image/svg+xml: application/octet-stream
  application/x-ndjson: application/octet-stream
  text/csv: application/octet-stream
