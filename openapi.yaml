openapi: 3.1.0
info:
  title: ecoroute
  description: 'Eco-routing: which way costs the least energy. Native API under /v1 (coordinates are [lon, lat], GeoJSON order) and OSRM-compatible /route, /table and /nearest.'
  license:
    name: MIT OR Apache-2.0
  version: 0.1.0
paths:
  /health:
    get:
      tags:
      - ops
      summary: 'Alive: the process answers.'
      operationId: health
      responses:
        '200':
          description: The process is alive
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /metrics:
    get:
      tags:
      - ops
      summary: |-
        Prometheus text exposition: request counts and latency histograms by route and
        status, requests in flight, graph size.
      operationId: metrics_text
      responses:
        '200':
          description: Prometheus text format
          content:
            text/plain:
              schema:
                type: string
  /ready:
    get:
      tags:
      - ops
      summary: 'Ready: the graph is loaded and every backend (the database, once there is one) answers.'
      operationId: ready
      responses:
        '200':
          description: Ready to route
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'
        '503':
          description: Not ready; the body says why
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Readiness'
components:
  schemas:
    CheckResult:
      type: object
      required:
      - name
      - ok
      properties:
        error:
          type:
          - string
          - 'null'
        name:
          type: string
        ok:
          type: boolean
    ErrorBody:
      type: object
      description: The body of every error answer.
      required:
      - code
      - message
      properties:
        code:
          type: string
          description: A stable machine-readable code, e.g. `InvalidCoordinate`, `NoRoute`, `TooBig`.
        message:
          type: string
          description: What went wrong, naming the field or parameter.
    GraphInfo:
      type: object
      required:
      - source
      - nodes
      - edges
      properties:
        edges:
          type: integer
          format: int64
          minimum: 0
        nodes:
          type: integer
          format: int64
          minimum: 0
        source:
          type: string
    Health:
      type: object
      required:
      - status
      - version
      properties:
        status:
          type: string
          description: Always `ok` while the process answers.
        version:
          type: string
    Readiness:
      type: object
      required:
      - status
      - graph
      - checks
      properties:
        checks:
          type: array
          items:
            $ref: '#/components/schemas/CheckResult'
        graph:
          $ref: '#/components/schemas/GraphInfo'
        status:
          type: string
          description: '`ready`, or `not_ready` (with status 503) when the graph is empty or a backend fails.'
tags:
- name: native
  description: ecoroute's own JSON API
- name: osrm
  description: OSRM-compatible endpoints
- name: ops
  description: Health, readiness and metrics
