{#- Macros shared by modelDescription2.in.xml and modelDescription3.in.xml; renders no file.
    `a` quotes an attribute value (xml.sax.saxutils.quoteattr). -#}
{% macro head(resolved, fmi, identifier, guid) %}
{% set model = resolved.model %}
{% set gen = resolved.generator %}
<?xml version="1.0" encoding="UTF-8"?>
<!-- {{ resolved.generated }} -->
<fmiModelDescription
  fmiVersion="{{ fmi }}.0"
  modelName={{ identifier | a }}
  {{ "guid" if fmi == 2 else "instantiationToken" }}={{ guid | a }}
  description={{ "PCVCC velocity controller of model %r (DNN solver), a sampled controller stepping at t = k h, h = %s s" | format(model.name, model.period_s | g) | a }}
  generationTool={{ "pcvcc %s (CasADi %s, Pinocchio %s)" | format(gen.pcvcc, gen.casadi, gen.pinocchio) | a }}
  version={{ version | a }}
  license="BSD-3-Clause"
{% if fmi == 2 %}
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
{% else %}
  variableNamingConvention="structured">
{% endif %}
{% endmacro %}

{% macro units(variables) %}
  <UnitDefinitions>
{% for unit in variables | map(attribute="unit") | select | unique | sort %}
    <Unit name={{ unit | a }}><BaseUnit{{ base_units(unit) }}/></Unit>
{% endfor %}
  </UnitDefinitions>
{% endmacro %}

{% macro categories_and_experiment(resolved, task) %}
  <LogCategories>
{% for _, cat, text in categories %}
    <Category name={{ cat | a }} description={{ ("%s (%s)" | format(text, "on from instantiation with loggingOn" if cat in logging_on else "on only when SetDebugLogging enables it")) | a }}/>
{% endfor %}
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime={{ task.duration | c_double | a }} stepSize={{ resolved.model.period_s | c_double | a }}/>
{% endmacro %}
