# Regenerate every paper figure and table, and keep the HTML report as an artifact.
name: report
on:
  push:
    branches: [main]
  workflow_dispatch:
jobs:
  report:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Tests
        run: bash .ci/run
        env:
          CI: "true"
      - name: Paper studies and report
        run: make report
      - uses: actions/upload-artifact@v4
        with:
          name: arcstudy-report
          path: |
            reports/index.html
            out/paper/*/manifest.json
