# hairdeform as an Open Job Description job (the job format of AWS Deadline Cloud; `openjd run`
# from PyPI's openjd-cli runs it on one machine). Steps: check the shot, capture once (cached by
# content), deform in contiguous frame chunks, assemble what spans the shot. A chunk's files do
# not depend on the chunking (docs/FARM.md), and a retried chunk skips its finished frames.
specificationVersion: 'jobtemplate-2023-09'
extensions:
- TASK_CHUNKING
name: 'hairdeform {{Param.Frames}}'
parameterDefinitions:
- name: Hairdeform
  type: STRING
  description: The hairdeform program (a path, or a name on PATH)
  default: hairdeform
- name: Groom
  type: PATH
  objectType: FILE
  dataFlow: IN
- name: GuidesRest
  type: PATH
  objectType: FILE
  dataFlow: IN
- name: GuidesAnim
  type: STRING
  description: "Animated guides, a pattern with $F4 (or $F, ####)"
- name: SkinRest
  type: STRING
  description: Skin mesh at rest (empty for none)
  default: ''
- name: SkinAnim
  type: STRING
  description: Animated skin, a pattern or a .pc2 (empty for none)
  default: ''
- name: Frames
  type: STRING
  description: The shot, A-B
- name: ChunkSize
  type: INT
  default: 8
  minValue: 1
  maxValue: 150
- name: Settings
  type: STRING
  description: "Parameters as a JSON object (what `hairdeform params` prints; {} for the defaults)"
  default: '{}'
- name: OutDir
  type: PATH
  objectType: DIRECTORY
  dataFlow: OUT
steps:
- name: Check
  script:
    actions:
      onRun:
        command: bash
        args: ['{{Task.File.Run}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        mkdir -p '{{Param.OutDir}}'
        skin=()
        [ -n '{{Param.SkinRest}}' ] && skin=(--skin-rest '{{Param.SkinRest}}' --skin-anim '{{Param.SkinAnim}}')
        # The groom is left to the capture step, which reads it anyway and fails as cleanly.
        '{{Param.Hairdeform}}' check --guides-rest '{{Param.GuidesRest}}' \
          --guides-anim '{{Param.GuidesAnim}}' --frames '{{Param.Frames}}' "${skin[@]}" \
          --report '{{Param.OutDir}}/check.json'
- name: Capture
  dependencies:
  - dependsOn: Check
  script:
    actions:
      onRun:
        command: bash
        args: ['{{Task.File.Run}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        cat > '{{Param.OutDir}}/params.json' <<'PARAMS'
        {{Param.Settings}}
        PARAMS
        '{{Param.Hairdeform}}' capture --groom '{{Param.Groom}}' --guides-rest '{{Param.GuidesRest}}' \
          --params '{{Param.OutDir}}/params.json' --out-dir '{{Param.OutDir}}/cache' \
          > '{{Param.OutDir}}/capture.path.tmp'
        mv '{{Param.OutDir}}/capture.path.tmp' '{{Param.OutDir}}/capture.path'
- name: Deform
  dependencies:
  - dependsOn: Capture
  parameterSpace:
    taskParameterDefinitions:
    - name: Frame
      type: CHUNK[INT]
      range: '{{Param.Frames}}'
      chunks:
        defaultTaskCount: '{{Param.ChunkSize}}'
        rangeConstraint: CONTIGUOUS
  script:
    actions:
      onRun:
        command: bash
        args: ['{{Task.File.Run}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        out='{{Param.OutDir}}'
        skin=()
        [ -n '{{Param.SkinRest}}' ] && skin=(--skin-rest '{{Param.SkinRest}}' --skin-anim '{{Param.SkinAnim}}')
        mkdir -p "$out/reports"
        '{{Param.Hairdeform}}' deform --groom "$(cat "$out/capture.path")" \
          --guides-rest '{{Param.GuidesRest}}' --guides-anim '{{Param.GuidesAnim}}' "${skin[@]}" \
          --params "$out/params.json" --frames '{{Task.Param.Frame}}' --shot-frames '{{Param.Frames}}' \
          --skip-existing --out "$out/groom."'$F4'".bgeo.sc" --out "$out/usd/groom."'$F4'".usda" \
          --out "$out/vtk/groom."'$F4'".vtp" --report "$out/reports/chunk.{{Task.Param.Frame}}.json"
- name: Assemble
  dependencies:
  - dependsOn: Deform
  script:
    actions:
      onRun:
        command: bash
        args: ['{{Task.File.Run}}']
    embeddedFiles:
    - name: Run
      type: TEXT
      data: |
        set -euo pipefail
        out='{{Param.OutDir}}'
        '{{Param.Hairdeform}}' assemble --frames '{{Param.Frames}}' --params "$out/params.json" \
          --in "$out/usd/groom."'$F4'".usda" --out "$out/groom.usda" \
          --reports "$out"/reports/chunk.*.json --report "$out/shot.json"
        '{{Param.Hairdeform}}' assemble --frames '{{Param.Frames}}' --params "$out/params.json" \
          --in "$out/vtk/groom."'$F4'".vtp" --out "$out/vtk/groom.pvd"
